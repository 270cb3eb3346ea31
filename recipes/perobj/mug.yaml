# Table I for one shared ACRONYM mug (Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552,
# a short mug with a handle; picked by recipes/perobj/screen_mugs.yaml, see docs/experiments/table1.md):
# The settings are recipes/perobj/base.yaml's (relabel, filter, 100 clouds, 1M queries, a
# pretrained encoder, the 8 x 512 field in the cloud frame, the level-set evaluation).
#   build/apps/ngdf run recipes/perobj/mug.yaml
# Without the contact filter (positives = every Bullet success), in its own workdir:
#   build/apps/ngdf run recipes/perobj/mug.yaml --set stages.queries.positives=relabel --workdir work/acronym_perobj_mug_nofilter
# With the filter's robustness test (positives whose offset copies hold) and the clearance term:
#   build/apps/ngdf run recipes/perobj/mug.yaml --workdir work/acronym_perobj_mug_robust --set stages.filter.robust_offsets=8 --set stages.filter.robust_min_held=0.875 --set stages.levelset.clearance_weight=100
# The headline protocol (robust filter, clearance term, cosine rate, a three-member ensemble) in
# one command: build/apps/ngdf run recipes/table1/mug.yaml
# Results and wall times: docs/experiments/table1.md ("Level-set evaluation").
base: base.yaml
name: acronym_perobj_mug
workdir: ../../work/acronym_perobj_mug
objects:
  categories: [Mug]
  include: ["Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552"]
