# Table II's cloud-only row for Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158 with the field in the cloud's
# revolution axes (recipes/table2/base.yaml), after recipes/table1/bowl.yaml (whose field in the
# object's axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1/bowl.yaml && build/apps/ngdf run recipes/table2/bowl.yaml
base: base.yaml
name: plan_revolution_bowl
workdir: ../../work/plan_revolution_bowl
upstream: ../table1/bowl.yaml  # its field, in the object's axes, is the known-axes oracle
objects: upstream
stages:
  plan:
    oracle_models:
      - "{upstream}/export/ngdf_model.h5"
      - "{upstream}/export/ngdf_model_member_1.h5"
      - "{upstream}/export/ngdf_model_member_2.h5"
