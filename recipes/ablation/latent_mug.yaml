# The latent ablation (a field with and without the shape latent) on the Table I mug
# (Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552), as recipes/ablation/latent_bottle.yaml does
# it for the bottle: recipes/perobj/mug.yaml with 60 epochs of occupancy pretraining, the
# original's rotation augmentation (0.7) and the network frame's z read from each cloud's latent
# (cloud_axes: latent_fit), so the field is never told the object's pose. The encoder-free field
# and the field in the cloud's revolution axes, each in its own workdir:
#   build/apps/ngdf run recipes/ablation/latent_mug.yaml
#   build/apps/ngdf run recipes/ablation/latent_mug.yaml --workdir work/ablation_latent_mug_zero \
#       --set stages.train.latent=zero --set stages.train.cloud_axes=world
#   build/apps/ngdf run recipes/ablation/latent_mug.yaml --workdir work/ablation_latent_mug_revolution \
#       --set stages.train.cloud_axes=revolution
# Compare train/log.csv (validation_l1). Results: docs/experiments/encoder.md ("Shape encoder").
base: ../perobj/mug.yaml
name: ablation_latent_mug
workdir: ../../work/ablation_latent_mug
stages:
  pretrain:
    epochs: 60                       # the per-object recipes' 6 leave the latent rank one
  train:
    cloud_axes: latent_fit           # z read from the latent by a readout fitted to the training clouds
    rotation_augmentation: 0.7       # the original's
