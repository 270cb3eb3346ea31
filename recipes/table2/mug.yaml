# Table II's cloud-only row for Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552 with the field in the cloud's
# revolution axes (recipes/table2/base.yaml), after recipes/table1/mug.yaml (whose field in the
# object's axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1/mug.yaml && build/apps/ngdf run recipes/table2/mug.yaml
base: base.yaml
name: plan_revolution_mug
workdir: ../../work/plan_revolution_mug
upstream: ../table1/mug.yaml  # its field, in the object's axes, is the known-axes oracle
objects: upstream
stages:
  plan:
    oracle_models:
      - "{upstream}/export/ngdf_model.h5"
      - "{upstream}/export/ngdf_model_member_1.h5"
      - "{upstream}/export/ngdf_model_member_2.h5"
