# Table II for Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678 in one command:
# build/apps/ngdf run recipes/plan_bottle.yaml
base: plan_base.yaml
name: plan_bottle
workdir: ../work/plan_bottle
objects:
  categories: [Bottle]
  include: ["Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678"]
