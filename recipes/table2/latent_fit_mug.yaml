# Table II for Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552 in one command, after recipes/table1/mug.yaml (whose field in the object's
# axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1/mug.yaml && build/apps/ngdf run recipes/table2/latent_fit_mug.yaml
# The field the planner uses is this recipe's own (recipes/table2/latent_fit_base.yaml: the cloud alone fixes its frame).
base: latent_fit_base.yaml
name: plan_mug
workdir: ../../work/plan_mug
upstream: ../table1/mug.yaml  # its field, in the object's axes, is the known-axes oracle
objects: upstream
stages:
  plan:
    oracle_models:
      - "{upstream}/export/ngdf_model.h5"
      - "{upstream}/export/ngdf_model_member_1.h5"
      - "{upstream}/export/ngdf_model_member_2.h5"
