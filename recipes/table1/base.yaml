# The Table I headline protocol (docs/results.md, 2026-12-15 at 8c87811) over the per-object
# settings: positives whose 8 randomly offset copies hold in at least 7 (robust filter), the
# clearance term in the descent's last 500 steps, a cosine learning rate, and an ensemble of
# three trainings of the same data (run seeds 0, 1, 2) exported together and averaged by the
# level-set stage. recipes/table1/{bottle,bowl,mug}.yaml add the object.
base: ../perobj/base.yaml
stages:
  filter:
    robust_offsets: 8
    robust_min_held: 0.875
  train:
    learning_rate_schedule: cosine
    ensemble: 3
  levelset:
    clearance_weight: 100
