# The bottle category field of recipes/category/bottle.yaml as the mean of three trainings of the same data
# (run seeds 0, 1, 2), as Table I's fields are (recipes/table1/base.yaml): the members are exported
# together and the level-set stage descends their mean on the four held-out bottles.
#   build/apps/ngdf run recipes/category/bottle_ensemble.yaml
base: bottle.yaml
name: category_bottle_ensemble
workdir: ../../work/category_bottle_ensemble
stages:
  train:
    ensemble: 3
