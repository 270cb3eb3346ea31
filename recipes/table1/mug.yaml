# Table I's headline for Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552
# in one command: build/apps/ngdf run recipes/table1/mug.yaml
# The per-object recipe (recipes/perobj/mug.yaml) with the headline protocol of recipes/table1/base.yaml:
# the filter's robustness test, the clearance term, a cosine learning rate and three members
# trained by the train stage (run seeds 0, 1, 2) whose mean the level-set stage descends.
base: base.yaml
name: table1_mug
workdir: ../../work/table1_mug
objects:
  categories: [Mug]
  include: ["Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552"]
