# Occupancy pretraining of the VN encoder on the shared ACRONYM objects (10% held out for the
# IoU), the cached latents of every cloud, and the latent ablation of the train stage on one mug:
#   build/apps/ngdf run recipes/pretrain/acronym.yaml                       # encoder latents
#   build/apps/ngdf run recipes/pretrain/acronym.yaml --set stages.train.latent=zero   # zero latent
# Results and timings: docs/experiments/encoder.md ("Shape encoder").
name: pretrain_acronym
workdir: ../../work/pretrain_acronym
seed: 0
threads: 0

objects:
  source: acronym
  root: ../../../shared/data/acronym
  categories: [Bottle, Bowl, Mug]
  include: ["*"]

stages:
  ingest:
    require_watertight: false
  render:
    clouds_per_object: 10            # NDF renders many more; 10 keeps a 2-core run in minutes
    points: 1500
  occupancy:
    points: 10000
  pretrain:                          # NDF's encoder and decoder at full size
    batch_size: 16
    epochs: 8
    learning_rate: 0.0005            # NDF: 1e-4 over 50-100 epochs; we run 8
    points_per_sample: 1500
    held_out_fraction: 0.1
    validation_clouds: 2
    checkpoint_every: 50
    log_every: 5
  embed: {}
  queries:
    count: 200000
    positives: source
  train:
    objects: [Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903]
    frame: cloud                     # each row in one of the mug's 10 rendered (randomly rotated) views
    latent: cached
    latent_dim: 768
    rotation_augmentation: 0.7       # the original's
    batch_size: 64
    steps: 20000
    learning_rate: 0.0003
    checkpoint_every: 5000
    log_every: 500
    validate_every: 5000
  export: {}
