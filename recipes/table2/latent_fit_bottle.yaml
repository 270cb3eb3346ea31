# Table II for Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678 in one command, after recipes/table1/bottle.yaml (whose field in the object's
# axes is the known-axes oracle):
#   build/apps/ngdf run recipes/table1/bottle.yaml && build/apps/ngdf run recipes/table2/latent_fit_bottle.yaml
# The field the planner uses is this recipe's own (recipes/table2/latent_fit_base.yaml: the cloud alone fixes its frame).
base: latent_fit_base.yaml
name: plan_bottle
workdir: ../../work/plan_bottle
upstream: ../table1/bottle.yaml  # its field, in the object's axes, is the known-axes oracle
objects: upstream
stages:
  plan:
    oracle_models:
      - "{upstream}/export/ngdf_model.h5"
      - "{upstream}/export/ngdf_model_member_1.h5"
      - "{upstream}/export/ngdf_model_member_2.h5"
