# Table II's cloud-only row for Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552 with the field in the cloud's
# revolution axes (plan_revolution_base.yaml), after recipes/table1_mug.yaml (whose field in the
# object's axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1_mug.yaml && build/apps/ngdf run recipes/plan_revolution_mug.yaml
base: plan_revolution_base.yaml
name: plan_revolution_mug
workdir: ../work/plan_revolution_mug
objects:
  categories: [Mug]
  include: ["Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552"]
stages:
  plan:
    oracle_models:
      - ../work/table1_mug/export/ngdf_model.h5
      - ../work/table1_mug/export/ngdf_model_member_1.h5
      - ../work/table1_mug/export/ngdf_model_member_2.h5
