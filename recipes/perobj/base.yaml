# The shared settings of the per-object Table I recipes (recipes/perobj/{bottle,bowl,mug}.yaml),
# which add their object and workdir with `base: base.yaml`:
# Bullet relabel, contact filter, 100 clouds, 1M queries, an encoder pretrained on the object's
# clouds, the full-size field (8 x 512) in the cloud frame with cached latents, and the level-set
# evaluation from 50 held-out queries with held-out clouds. The headline protocol (robust filter,
# clearance term, cosine rate, a three-member ensemble) is recipes/table1/base.yaml over this file.
seed: 0
threads: 0

objects:
  source: acronym
  root: ../../../shared/data/acronym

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
    epochs: 6
    learning_rate: 0.0005
    points_per_sample: 1500
    held_out_fraction: 0
    clouds_per_object: 80            # the training clouds only: the last 20 are held out for the evaluation
    checkpoint_every: 20
    log_every: 5
  embed: {}
  train:
    frame: cloud
    cloud_axes: object               # the original's training frame: cloud mean, object axes
    held_out_clouds: 0.2             # the original's 80/20 cloud split; the evaluation uses the 20
    latent: cached
    latent_dim: 768
    rotation_augmentation: 0         # the evaluation never rotates; the original trains with 0.7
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
