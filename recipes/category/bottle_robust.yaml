# The bottle category field of recipes/category/bottle.yaml trained on robust positives only: every
# Bullet positive (any contact normals) whose 8 randomly offset copies hold in at least 7 of the
# shake tests (the robustness test of recipes/table1/base.yaml, whose O1 goals and fields reach 0.93-0.97
# in Table II). The same 13 training bottles and 4 held out.
#   build/apps/ngdf run recipes/category/bottle_robust.yaml
base: bottle.yaml
name: category_bottle_robust
workdir: ../../work/category_bottle_robust
stages:
  filter:
    max_cosine: 1.0                  # any contact normals: the robustness test is the filter
    robust_offsets: 8
    robust_min_held: 0.875
  queries:
    positives: filter
