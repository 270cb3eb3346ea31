# Table II for Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678 in one command, after recipes/table1_bottle.yaml (whose field in the object's
# axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1_bottle.yaml && build/apps/ngdf run recipes/plan_bottle.yaml
# The field the planner uses is this recipe's own (plan_base.yaml: the cloud alone fixes its frame).
base: plan_base.yaml
name: plan_bottle
workdir: ../work/plan_bottle
objects:
  categories: [Bottle]
  include: ["Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678"]
stages:
  plan:
    oracle_models:
      - ../work/table1_bottle/export/ngdf_model.h5
      - ../work/table1_bottle/export/ngdf_model_member_1.h5
      - ../work/table1_bottle/export/ngdf_model_member_2.h5
