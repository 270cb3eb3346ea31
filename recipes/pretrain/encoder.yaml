# The shipped shape encoder: occupancy pretraining of a medium VN-PointNet encoder (hidden 64,
# 128 latent 3-vectors, 5 blocks; decoder 128 wide, 5 blocks) on every shared ACRONYM object but a
# held-out split fixed before the first run: the 15% of each category with the smallest hash of
# (seed 0, id) (stages.pretrain.held_out_by_category), 12 objects.
#
# The data is made to teach shape and pose rather than a rendering cue (encoder-notes):
#   - the camera rig is turned uniformly at random per cloud (views from every side, below too),
#     so no world direction marks the unseen side; the render manifest reports the cue left;
#   - each cloud's mesh is scaled by per-axis factors in [0.8, 1.25] (NDF's anisotropic scale
#     augmentation), the occupancy points with it;
#   - 100 clouds per object; 103,823 labelled points per object on NDF's jittered grid, 1,500 fresh
#     ones per cloud and step; NDF's conv_pos slope 0.2.
#   - a frame head (stages.pretrain.frame_loss_weight) trains beside the occupancy: two equivariant
#     directions read from the latent, pulled toward the object's z axis (every object) and x axis
#     (mugs, whose handle the ingest stage's canonical_turn puts on +x), so that the latent must
#     carry the object's pose, the turn about the axis included. The weight 0.5 was chosen before
#     any run with it (the BCE starts near 0.35, the frame loss near 1).
# A long job (hours on 2 cores): it checkpoints every 250 steps and resumes from the newest
# checkpoint when rerun, so an interrupted run loses at most 250 steps:
#   build/apps/ngdf run recipes/pretrain/encoder.yaml
# Its log (pretrain/log.csv) reports at every evaluation the held-out IoU at logit 0 and at the best
# threshold, the training objects' IoU, and the latent's eigenvalue fractions.
#
# collapse_check_step (off by default) is 10000 rather than the 2000 first planned, set after the
# first run of this recipe (2026-12-24) was seen: at step 250 the held-out latents were already rank 1 (second fraction
# below 1e-4) but no longer leaning to world z (mean |cos| 0.46-0.57, chance 0.5), so the
# principal direction follows the object rather than the cameras. For bottles and bowls (surfaces
# of revolution) an axis is nearly all of the occupancy; whether the mugs' handles bring a second
# direction later is what this run measures, so it is not stopped at 2000 steps.
name: pretrain_encoder
workdir: ../../work/pretrain_encoder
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
    canonical_turn: farthest_along_x
  render:
    clouds_per_object: 100
    points: 1500
    camera_rig: uniform
    object_scale_range: [0.8, 1.25]
  occupancy:
    points: 100000
    sampling: jittered_grid
  pretrain:
    hidden: 64
    latent_channels: 128
    encoder_blocks: 5
    conv_pos_slope: 0.2
    decoder_width: 128
    decoder_blocks: 5
    held_out_by_category: true
    held_out_fraction: 0.15
    batch_size: 16
    steps: 30000
    learning_rate: 0.0005
    learning_rate_schedule: cosine
    points_per_sample: 1500
    validation_clouds: 4
    validation_points: 20000
    train_iou_objects: 12
    validate_every: 500
    checkpoint_every: 250
    log_every: 25
    collapse_check_step: 10000
    frame_loss_weight: 0.5
    frame_turn_categories: [Mug]
