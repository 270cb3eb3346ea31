# Table II's cloud-only row for Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678 with the field in the cloud's
# revolution axes (recipes/table2/base.yaml), after recipes/table1/bottle.yaml (whose field in the
# object's axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1/bottle.yaml && build/apps/ngdf run recipes/table2/bottle.yaml
base: base.yaml
name: plan_revolution_bottle
workdir: ../../work/plan_revolution_bottle
upstream: ../table1/bottle.yaml  # its field, in the object's axes, is the known-axes oracle
objects: upstream
stages:
  plan:
    oracle_models:
      - "{upstream}/export/ngdf_model.h5"
      - "{upstream}/export/ngdf_model_member_1.h5"
      - "{upstream}/export/ngdf_model_member_2.h5"
