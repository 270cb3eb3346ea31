# Trains the grasp distance field of one shared ACRONYM mug (Mug_10f6e09036350e92b3f21f1137c3c347,
# scale 0.000268)
# in its own, fixed pose: no shape latent, the original's decoder (8 x 512, weight norm on layers
# 1-8, softplus, L1, Adam 1e-4, batch 20), 1M queries labelled against the FleX positives.
#   build/apps/ngdf run recipes/trainer/mug_fixed_pose.yaml
# Results and timings: docs/experiments/trainer.md ("Trainer").
name: train_mug_fixed_pose
workdir: ../../work/train_mug_fixed_pose
seed: 0
threads: 0

objects:
  source: acronym
  root: ../../../shared/data/acronym
  categories: [Mug]
  include: ["Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903"]

stages:
  ingest:
    require_watertight: false
  queries:
    count: 1000000
    positives: source
  train:
    frame: object              # the object's own frame: one fixed pose
    latent: none
    batch_size: 20
    epochs: 3
    learning_rate: 0.0001
    checkpoint_every: 10000
    log_every: 2000
  export: {}
