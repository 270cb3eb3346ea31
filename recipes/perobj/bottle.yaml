# Table I for one shared ACRONYM bottle (Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678):
# The settings are recipes/perobj/base.yaml's (relabel, filter, 100 clouds, 1M queries, a
# pretrained encoder, the 8 x 512 field in the cloud frame, the level-set evaluation).
#   build/apps/ngdf run recipes/perobj/bottle.yaml
# Without the contact filter (positives = every Bullet success), in its own workdir:
#   build/apps/ngdf run recipes/perobj/bottle.yaml --set stages.queries.positives=relabel --workdir work/acronym_perobj_bottle_nofilter
# With the filter's robustness test (positives whose offset copies hold) and the clearance term:
#   build/apps/ngdf run recipes/perobj/bottle.yaml --workdir work/acronym_perobj_bottle_robust --set stages.filter.robust_offsets=8 --set stages.filter.robust_min_held=0.875 --set stages.levelset.clearance_weight=100
# The headline protocol (robust filter, clearance term, cosine rate, a three-member ensemble) in
# one command: build/apps/ngdf run recipes/table1/bottle.yaml
# Results and wall times: docs/experiments/table1.md ("Level-set evaluation").
base: base.yaml
name: acronym_perobj_bottle
workdir: ../../work/acronym_perobj_bottle
objects:
  categories: [Bottle]
  include: ["Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678"]
