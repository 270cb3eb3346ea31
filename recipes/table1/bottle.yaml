# Table I's headline for Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678
# in one command: build/apps/ngdf run recipes/table1/bottle.yaml
# The per-object recipe (recipes/perobj/bottle.yaml) with the headline protocol of recipes/table1/base.yaml:
# the filter's robustness test, the clearance term, a cosine learning rate and three members
# trained by the train stage (run seeds 0, 1, 2) whose mean the level-set stage descends.
base: base.yaml
name: table1_bottle
workdir: ../../work/table1_bottle
objects:
  categories: [Bottle]
  include: ["Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678"]
