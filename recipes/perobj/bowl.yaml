# Table I for one shared ACRONYM bowl (Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158):
# The settings are recipes/perobj/base.yaml's (relabel, filter, 100 clouds, 1M queries, a
# pretrained encoder, the 8 x 512 field in the cloud frame, the level-set evaluation).
#   build/apps/ngdf run recipes/perobj/bowl.yaml
# Without the contact filter (positives = every Bullet success), in its own workdir:
#   build/apps/ngdf run recipes/perobj/bowl.yaml --set stages.queries.positives=relabel --workdir work/acronym_perobj_bowl_nofilter
# With the filter's robustness test (positives whose offset copies hold) and the clearance term:
#   build/apps/ngdf run recipes/perobj/bowl.yaml --workdir work/acronym_perobj_bowl_robust --set stages.filter.robust_offsets=8 --set stages.filter.robust_min_held=0.875 --set stages.levelset.clearance_weight=100
# The headline protocol (robust filter, clearance term, cosine rate, a three-member ensemble) in
# one command: build/apps/ngdf run recipes/table1/bowl.yaml
# Results and wall times: docs/experiments/table1.md ("Level-set evaluation").
base: base.yaml
name: acronym_perobj_bowl
workdir: ../../work/acronym_perobj_bowl
objects:
  categories: [Bowl]
  include: ["Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158"]
