# The bowl category field on the shipped shape encoder (models/pretrained/vn_encoder.h5), as
# recipes/category/mug_frame_head.yaml does it for the mugs: the latents and the network frame
# (cloud_axes: frame_head, the encoder's z direction; x from the latent as well) come from the
# encoder, so the field is never told the object's pose. Settings otherwise
# recipes/category/bowl.yaml's, with its split (the same training and held-out objects) and clouds
# from the encoder's camera rig; no pretraining of its own. Which held-out objects the encoder
# trained on: docs/experiments/category.md.
#   build/apps/ngdf run recipes/category/bowl_frame_head.yaml
base: bowl.yaml
name: category_bowl_frame_head
workdir: ../../work/category_bowl_frame_head
stages:
  render:
    camera_rig: uniform              # the encoder's cameras (no scale augmentation: grasps keep their size)
  occupancy: false
  pretrain: false
  embed:
    encoder: ../../models/pretrained/vn_encoder.h5
  train:
    cloud_axes: frame_head
    latent_dim: 384                  # the encoder's 128 latent 3-vectors
