# The bowl category field from the cloud alone (recipes/category/bowl_frame_head.yaml) as the mean
# of three trainings of the same data (run seeds 0, 1, 2), as recipes/category/bowl_ensemble.yaml
# does it for the field told the object's axes.
#   build/apps/ngdf run recipes/category/bowl_frame_head_ensemble.yaml
base: bowl_frame_head.yaml
name: category_bowl_frame_head_ensemble
workdir: ../../work/category_bowl_frame_head_ensemble
stages:
  train:
    ensemble: 3
