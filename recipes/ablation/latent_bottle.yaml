# The latent ablation (a field with and without the shape latent) on one shared ACRONYM bottle
# (Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678): recipes/perobj/bottle.yaml
# with 60 epochs of occupancy pretraining, the original's rotation augmentation (0.7) and the
# network frame read from each cloud's latent (cloud_axes: latent_fit), so the field is never told
# the object's pose. The encoder-free field it is compared with, in its own workdir:
#   build/apps/ngdf run recipes/ablation/latent_bottle.yaml
#   build/apps/ngdf run recipes/ablation/latent_bottle.yaml --workdir work/ablation_latent_bottle_zero \
#       --set stages.train.latent=zero --set stages.train.cloud_axes=world
# Compare train/log.csv (validation_l1). Results: docs/experiments/encoder.md ("Shape encoder").
name: ablation_latent_bottle
workdir: ../../work/ablation_latent_bottle
seed: 0
threads: 0

objects:
  source: acronym
  root: ../../../shared/data/acronym
  categories: [Bottle]
  include: ["Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678"]

stages:
  ingest:
    require_watertight: false
  relabel: {}                        # the Bullet shake test of all 2000 grasps
  filter:
    max_cosine: -0.98
  render:
    clouds_per_object: 100
    points: 1500
  queries:
    count: 1000000
    positives: filter                # the switch: relabel = without the contact filter
    near_fraction: 0.5               # half the queries near positives (2 cm, 0.2 rad): data for the zero level set
  occupancy:
    points: 10000
  pretrain:                          # NDF's encoder at full size, on this object's 80 training clouds
    batch_size: 8
    epochs: 60                       # the per-object recipes' 6 leave the latent rank one
    learning_rate: 0.0005
    points_per_sample: 1500
    held_out_fraction: 0
    clouds_per_object: 80            # the training clouds only: the last 20 are held out for the evaluation
    checkpoint_every: 20
    log_every: 5
  embed: {}
  train:
    frame: cloud
    cloud_axes: latent_fit           # z read from the latent by a readout fitted to the training clouds
    held_out_clouds: 0.2             # the original's 80/20 cloud split; the evaluation uses the 20
    latent: cached
    latent_dim: 768
    rotation_augmentation: 0.7       # the original's
    batch_size: 64
    epochs: 3
    learning_rate: 0.0003
    checkpoint_every: 5000
    log_every: 1000
  export: {}
  levelset:
    samples: 50
    steps: 3000
    learning_rate: 0.001
    clearance_weight: 0              # the paper's protocol; 100 keeps the hand off the seen cloud in the last 500 steps
