# Table II for the bottle category field on the held-out Table I bottle (Bottle_10d3), a shape its
# training never saw, after recipes/category/bottle.yaml (whose field, in the object's axes, is the
# known-axes oracle):
#   build/apps/ngdf run recipes/category/bottle.yaml && build/apps/ngdf run recipes/category/bottle_plan.yaml
# The field the planner uses is this recipe's own: recipes/category/bottle.yaml's data and encoder, with a
# network frame the cloud alone fixes, as recipes/table2/latent_fit_base.yaml does for one object (z read from the
# latent by a readout fitted on the training clouds, augmentation 0.7).
# Results: docs/experiments/category.md ("Category fields").
base: bottle.yaml
name: category_bottle_plan
workdir: ../../work/category_bottle_plan
upstream: bottle.yaml
stages:
  train:
    cloud_axes: latent_fit
    rotation_augmentation: 0.7
  plan:
    objects: [Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678]
    trials: 30
    variants: [ngdf, ngdf_known_axes, o1]
    oracle_models: ["{upstream}/export/ngdf_model.h5"]
