# The shipped encoder (models/pretrained/vn_encoder.h5) fine-tuned for what a depth camera sees:
# each cloud through 1 to 4 of the rig's cameras (stages.render.views_per_cloud), with a depth
# camera's errors (1 mm + 0.0019 z^2 noise, 1% dropout, loss rising to 50% at grazing incidence
# from 60 deg, inverse depth quantised at 0.0027 / m: the synthetic scenes' sensor model of
# docs/experiments/captures.md, not tuned here). Why: from one view the shipped encoder's frame
# head is 13-23 deg off on held-out objects and 95 deg off on the real mustard capture
# (docs/experiments/encoder.md). Everything else is recipes/pretrain/encoder.yaml's, the split
# included (the same seed and objects give the same 12 held-out objects). Resumable:
#   build/apps/ngdf run recipes/pretrain/encoder_views.yaml
base: encoder.yaml
name: pretrain_encoder_views
workdir: ../../work/pretrain_encoder_views
stages:
  render:
    views_per_cloud: [1, 4]
    depth_noise_m: 0.001
    depth_noise_per_m2: 0.0019
    dropout: 0.01
    grazing_dropout: 0.5
    depth_quantization_per_m2: 0.0027
  pretrain:
    initial_encoder: ../../models/pretrained/vn_encoder.h5
    steps: 6000                      # about 16 epochs of the 6,100 training clouds
    learning_rate: 0.0002            # about the shipped run's cosine rate at its step 19000 (0.00015)
