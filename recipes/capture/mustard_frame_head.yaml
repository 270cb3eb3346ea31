# A cloud-only field for the shared mustard capture on the shipped shape encoder
# (models/pretrained/vn_encoder.h5): recipes/capture/mustard.yaml's data (the YCB mustard bottle's
# bare mesh, 2,000 sampled candidates shake-tested, one-camera clouds), with the encoder's latent
# and its frame head's axes (cloud_axes: frame_head) instead of a 60-epoch encoder of its own and
# a readout fitted to it. Neither the field nor the plan is told the object's pose or given its
# mesh. Then, as recipes/capture/mustard.yaml:
#   build/apps/ngdf run recipes/capture/mustard_frame_head.yaml
#   build/apps/ngdf perceive ../shared/data/real-captures/mustard_depth.npy --out work/capture_mustard_frame_head/capture \
#       --reference-mesh ../shared/data/ycb/mustard_bottle/textured.obj
#   build/apps/ngdf plan --capture work/capture_mustard_frame_head/capture --model work/capture_mustard_frame_head/export/ngdf_model.h5
# (the reference mesh is registered for the execution check alone; the plan does not read it).
base: mustard.yaml
name: capture_mustard_frame_head
workdir: ../../work/capture_mustard_frame_head
stages:
  occupancy: false
  pretrain: false
  embed:
    encoder: ../../models/pretrained/vn_encoder.h5
  train:
    cloud_axes: frame_head
    latent_dim: 384                  # the encoder's 128 latent 3-vectors
