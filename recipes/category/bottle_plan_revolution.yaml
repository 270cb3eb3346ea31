# Table II for the bottle category field on the held-out Table I bottle (Bottle_10d3), as
# recipes/category/bottle_plan.yaml, with the planner's field in the cloud's revolution axes (cloud_axes:
# revolution, fitted to the cloud alone) instead of the latent readout, after
# recipes/category/bottle.yaml (whose field, in the object's axes, is the known-axes oracle):
#   build/apps/ngdf run recipes/category/bottle.yaml && build/apps/ngdf run recipes/category/bottle_plan_revolution.yaml
# Results: docs/experiments/category.md ("Category fields").
base: bottle.yaml
name: category_bottle_plan_revolution
workdir: ../../work/category_bottle_plan_revolution
upstream: bottle.yaml
stages:
  train:
    cloud_axes: revolution
    rotation_augmentation: 0.7
  plan:
    objects: [Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678]
    trials: 30
    variants: [ngdf, ngdf_known_axes, o1]
    oracle_models: ["{upstream}/export/ngdf_model.h5"]
    finger_collisions: true          # as recipes/table2/base.yaml
    finger_free_waypoints: 5
    finger_epsilon_m: 0.05
    coupled_fingers: true
    standoff_approach: true
