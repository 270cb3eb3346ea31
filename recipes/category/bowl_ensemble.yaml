# The bowl category field of recipes/category/bowl.yaml as the mean of three trainings of the same data
# (run seeds 0, 1, 2), as Table I's fields are (recipes/table1/base.yaml): the members are exported
# together and the level-set stage descends their mean on the four held-out bowls.
#   build/apps/ngdf run recipes/category/bowl_ensemble.yaml
base: bowl.yaml
name: category_bowl_ensemble
workdir: ../../work/category_bowl_ensemble
stages:
  train:
    ensemble: 3
