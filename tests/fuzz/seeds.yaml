# The smallest pipeline that writes one file of every ngdf.* schema, for the HDF5 fuzz target's
# seed corpus (scripts/fuzz.sh seeds runs it and copies one file of each stage into
# tests/fuzz/corpus/hdf5_raw/). Sizes are as small as each stage accepts.
name: fuzz_seeds
workdir: ../../build-fuzz/seed_work
seed: 0
threads: 1
objects:
  source: procedural
  kinds: [mug, bowl]
  count: 1
  segments: 8
stages:
  ingest: {}
  sample_grasps:
    candidates: 6
  relabel:
    grasps: sample_grasps
  filter: {}
  render:
    clouds_per_object: 1
    points: 24
  queries:
    count: 40
    positives: relabel
  occupancy:
    points: 24
  pretrain:
    hidden: 4
    latent_channels: 4
    encoder_blocks: 1
    decoder_width: 4
    decoder_blocks: 1
    points_per_sample: 8
    batch_size: 1
    steps: 1
    held_out_fraction: 0.5
  embed: {}
  train:
    objects: [procedural_mug_000]
    frame: object
    latent: none
    hidden_width: 4
    hidden_layers: 1
    weight_norm_layers: [1]
    batch_size: 4
    steps: 2
  export: {}
