# The demo: procedural mugs, bottles and bowls, no download. Run with scripts/demo.sh, or
#   build/apps/ngdf run recipes/demo.yaml
# Every path is relative to this file. Any key can be overridden: --set stages.queries.count=5000
name: demo
workdir: ../work/demo      # stage outputs: <workdir>/<stage>/<object>.h5 + manifest.json
seed: 0                    # every random choice derives from this
threads: 0                 # 0 = all cores

objects:
  source: procedural       # acronym | meshes | procedural
  kinds: [mug, bottle, bowl]
  count: 2                 # objects per kind
  segments: 48             # facets around the axis

stages:
  ingest:
    require_watertight: true   # the procedural shapes are closed by construction
  sample_grasps:
    candidates: 150            # antipodal candidates per object (2000 for real datasets)
  relabel:
    grasps: sample_grasps      # shake-test the sampled candidates
  filter:
    max_cosine: -0.98          # keep positives whose contact normals oppose
  render:
    clouds_per_object: 10      # 100 for real datasets
    points: 1500
  queries:
    count: 20000               # 1,000,000 for real datasets
    positives: filter          # label against the filtered Bullet positives
    near_fraction: 0.5         # half the queries near positives: the field's zero level set gets data
  occupancy: false                 # the shipped encoder needs no pretraining: no occupancy labels
  pretrain: false                  # (recipes/pretrain/encoder.yaml trains it: models/pretrained/README.md)
  embed:                           # latents of every cloud from the shipped, frozen shape encoder
    encoder: ../models/pretrained/vn_encoder.h5
  train:
    objects: [procedural_mug_001]   # one object in a fixed pose: no shape latent needed
    frame: object
    latent: none
    hidden_width: 128              # 512 in the original
    hidden_layers: 4               # 8 in the original
    weight_norm_layers: [1, 2, 3, 4]
    batch_size: 64
    epochs: 10
    learning_rate: 0.0005
    checkpoint_every: 200          # resumable checkpoints under train/checkpoints/
    log_every: 50                  # rows of train/log.csv and train/loss.png
  export: {}                       # export/ngdf_model.h5 for the planner
  levelset:                        # Table I in small: descend the field from held-out queries, shake-test the result
    samples: 8                     # 50 in the paper
  plan:                            # Table II in small: Franka Panda reach-and-grasps with the field as goal, checked in Bullet
    trials: 2                      # orientations of the mug at (0.5, 0, 0.5) in the robot's base frame (30 per object in results)
    variants: [ngdf, o1]           # this demo field is trained in the object frame, so it is told the pose ("pose known")
    pictures: 2                    # plan/reach_<object>_<trial>_<variant>.png
