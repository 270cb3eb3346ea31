# The planner's fields (Table II, docs/results.md): the Table I protocol (recipes/table1/base.yaml) with a
# network frame that the cloud alone fixes. The encoder is pretrained for 60 epochs (its latent
# then holds the object's axis), the field's z axis is read from the latent by a readout fitted
# on the training clouds (cloud_axes: latent_fit), and training rotates rows as the original
# does (augmentation 0.7). One member: recipes/table2/latent_fit_{bottle,bowl,mug}.yaml add the object.
base: ../table1/base.yaml
stages:
  pretrain:
    epochs: 60
  train:
    cloud_axes: latent_fit
    rotation_augmentation: 0.7
    ensemble: 1
  plan:                              # Table II: 30 orientations, every planner
    trials: 30
    variants: [ngdf, ngdf_known_axes, o1, no_adam, no_initial_ik]
