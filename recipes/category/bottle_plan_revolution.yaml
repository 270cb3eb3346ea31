# Table II for the bottle category field on the held-out Table I bottle (Bottle_10d3), as
# recipes/category/bottle_plan.yaml, with the planner's field in the cloud's revolution axes (cloud_axes:
# revolution, fitted to the cloud alone) instead of the latent readout, after
# recipes/category/bottle.yaml (whose field, in the object's axes, is the known-axes oracle):
#   build/apps/ngdf run recipes/category/bottle.yaml && build/apps/ngdf run recipes/category/bottle_plan_revolution.yaml
# Results: docs/experiments/category.md ("Category fields").
base: bottle_plan.yaml              # its object, trials, planners and oracle (upstream: bottle.yaml)
name: category_bottle_plan_revolution
workdir: ../../work/category_bottle_plan_revolution
stages:
  train:
    cloud_axes: revolution
  plan:
    finger_collisions: true          # as recipes/table2/base.yaml
    finger_free_waypoints: 5
    finger_epsilon_m: 0.05
    coupled_fingers: true
    standoff_approach: true
