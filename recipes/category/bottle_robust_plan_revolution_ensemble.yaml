# Table II for the robust bottle category field on the held-out Table I bottle, with the planner's
# field in the cloud's revolution axes as the mean of three trainings of the same data (run seeds
# 0, 1, 2), as the single-object planner fields of recipes/table2/base.yaml are. Everything else
# is recipes/category/bottle_robust_plan_revolution.yaml; the known-axes oracle stays one field.
#   build/apps/ngdf run recipes/category/bottle_robust.yaml && build/apps/ngdf run recipes/category/bottle_robust_plan_revolution_ensemble.yaml
base: bottle_robust_plan_revolution.yaml
name: category_bottle_robust_plan_revolution_ensemble
workdir: ../../work/category_bottle_robust_plan_revolution_ensemble
stages:
  train:
    ensemble: 3
