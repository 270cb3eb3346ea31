# Table II's cloud-only row for Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678 with the field in the cloud's
# revolution axes (plan_revolution_base.yaml), after recipes/table1_bottle.yaml (whose field in the
# object's axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1_bottle.yaml && build/apps/ngdf run recipes/plan_revolution_bottle.yaml
base: plan_revolution_base.yaml
name: plan_revolution_bottle
workdir: ../work/plan_revolution_bottle
objects:
  categories: [Bottle]
  include: ["Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678"]
stages:
  plan:
    oracle_models:
      - ../work/table1_bottle/export/ngdf_model.h5
      - ../work/table1_bottle/export/ngdf_model_member_1.h5
      - ../work/table1_bottle/export/ngdf_model_member_2.h5
