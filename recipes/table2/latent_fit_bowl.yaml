# Table II for Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158 in one command, after recipes/table1/bowl.yaml (whose field in the object's
# axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1/bowl.yaml && build/apps/ngdf run recipes/table2/latent_fit_bowl.yaml
# The field the planner uses is this recipe's own (recipes/table2/latent_fit_base.yaml: the cloud alone fixes its frame).
base: latent_fit_base.yaml
name: plan_bowl
workdir: ../../work/plan_bowl
upstream: ../table1/bowl.yaml  # its field, in the object's axes, is the known-axes oracle
objects: upstream
stages:
  plan:
    oracle_models:
      - "{upstream}/export/ngdf_model.h5"
      - "{upstream}/export/ngdf_model_member_1.h5"
      - "{upstream}/export/ngdf_model_member_2.h5"
