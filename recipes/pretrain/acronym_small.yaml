# Occupancy pretraining of a small VN encoder (hidden 32, 64 latent 3-vectors, 3 blocks; decoder
# 128 wide, 3 blocks) on 40 clouds per shared ACRONYM object, many more steps than the full-size
# encoder can afford on 2 cores, with a cosine learning rate:
#   build/apps/ngdf run recipes/pretrain/acronym_small.yaml --only ingest,render,occupancy,pretrain,embed
# Per-epoch held-out IoU, speed and latent ranks: docs/experiments/encoder.md ("Shape encoder").
base: acronym.yaml
name: pretrain_acronym_small
workdir: ../../work/pretrain_acronym_small
stages:
  render:
    clouds_per_object: 40
  pretrain:
    hidden: 32
    latent_channels: 64
    encoder_blocks: 3
    decoder_width: 128
    decoder_blocks: 3
    epochs: 12
    learning_rate: 0.001
    learning_rate_schedule: cosine
    checkpoint_every: 100
    log_every: 10
  train:
    latent_dim: 192
