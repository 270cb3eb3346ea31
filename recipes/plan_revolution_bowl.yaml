# Table II's cloud-only row for Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158 with the field in the cloud's
# revolution axes (plan_revolution_base.yaml), after recipes/table1_bowl.yaml (whose field in the
# object's axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1_bowl.yaml && build/apps/ngdf run recipes/plan_revolution_bowl.yaml
base: plan_revolution_base.yaml
name: plan_revolution_bowl
workdir: ../work/plan_revolution_bowl
objects:
  categories: [Bowl]
  include: ["Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158"]
stages:
  plan:
    oracle_models:
      - ../work/table1_bowl/export/ngdf_model.h5
      - ../work/table1_bowl/export/ngdf_model_member_1.h5
      - ../work/table1_bowl/export/ngdf_model_member_2.h5
