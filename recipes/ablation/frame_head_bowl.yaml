# The latent ablation on the shipped shape encoder (models/pretrained/vn_encoder.h5): the Table I
# bowl's per-object field (recipes/perobj/bowl.yaml) with the encoder's latent and its frame
# head's axes (cloud_axes: frame_head), so the field is never told the object's pose, against
# the blind field (zero latent, world axes) on the same data. The original's rotation
# augmentation (0.7), as recipes/ablation/latent_bowl.yaml has it. Each in its own workdir:
#   build/apps/ngdf run recipes/ablation/frame_head_bowl.yaml
#   build/apps/ngdf run recipes/ablation/frame_head_bowl.yaml --workdir work/ablation_frame_head_bowl_blind \
#       --set stages.train.latent=zero --set stages.train.cloud_axes=world
# Compare train/log.csv (validation_l1). Results: docs/experiments/encoder.md.
base: ../perobj/bowl.yaml
name: ablation_frame_head_bowl
workdir: ../../work/ablation_frame_head_bowl
stages:
  occupancy: false
  pretrain: false
  embed:
    encoder: ../../models/pretrained/vn_encoder.h5
  train:
    cloud_axes: frame_head
    latent_dim: 384                  # the encoder's 128 latent 3-vectors
    rotation_augmentation: 0.7
