# The shipped encoder (models/pretrained/vn_encoder.h5) fine-tuned for what one camera sees: each
# cloud through 1 to 4 of the rig's cameras (stages.render.views_per_cloud). Why: from one view
# the shipped encoder's frame head is 13-23 deg off on held-out objects and 95 deg off on the real
# mustard capture (docs/experiments/encoder.md). No sensor model: the synthetic scenes' depth
# camera errors (docs/experiments/captures.md) moved the rendered latents of the YCB mug and bowl
# farther from the real captures' (scripts/latent_gap.py: gap 1.51x -> 2.36x and 1.57x -> 5.93x;
# the mustard's 2.70x -> 2.37x), so they were left out after that measurement on the three shared
# captures. Everything else is recipes/pretrain/encoder.yaml's, the split included (the same seed
# and objects give the same 12 held-out objects). Resumable:
#   build/apps/ngdf run recipes/pretrain/encoder_views.yaml
base: encoder.yaml
name: pretrain_encoder_views
workdir: ../../work/pretrain_encoder_views
stages:
  render:
    views_per_cloud: [1, 4]
  pretrain:
    initial_encoder: ../../models/pretrained/vn_encoder.h5
    steps: 6000                      # about 16 epochs of the 6,100 training clouds
    learning_rate: 0.0002            # about the shipped run's cosine rate at its step 19000 (0.00015)
