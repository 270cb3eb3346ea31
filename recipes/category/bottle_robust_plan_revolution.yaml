# Table II for the robust bottle category field (recipes/category/bottle_robust.yaml) on the held-out
# Table I bottle, with the planner's field in the cloud's revolution axes, as
# recipes/category/bottle_plan_revolution.yaml does for the field on every Bullet positive:
#   build/apps/ngdf run recipes/category/bottle_robust.yaml && build/apps/ngdf run recipes/category/bottle_robust_plan_revolution.yaml
base: bottle_robust.yaml
name: category_bottle_robust_plan_revolution
workdir: ../../work/category_bottle_robust_plan_revolution
upstream: bottle_robust.yaml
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
