# Table I's headline for Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158
# in one command: build/apps/ngdf run recipes/table1/bowl.yaml
# The per-object recipe (recipes/perobj/bowl.yaml) with the headline protocol of recipes/table1/base.yaml:
# the filter's robustness test, the clearance term, a cosine learning rate and three members
# trained by the train stage (run seeds 0, 1, 2) whose mean the level-set stage descends.
base: base.yaml
name: table1_bowl
workdir: ../../work/table1_bowl
objects:
  categories: [Bowl]
  include: ["Bowl_1be987c137d37f0b7c15f7bdb6fa82dd_0.009838107210871158"]
