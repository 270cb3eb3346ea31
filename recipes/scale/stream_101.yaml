# Out-of-core training on 102 procedural objects (34 mugs, bottles and bowls) with 1M labelled
# queries each, 4.1 GB of query files: the query rows need about 8 GiB in memory, so at
# memory_budget_mb 512 the train stage streams them (docs/experiments/scaling.md, "Beyond one machine").
# One object (procedural_bottle_009) has no positive after relabel and fails alone at queries;
# training runs on the other 101.
#   build/apps/ngdf run recipes/scale/stream_101.yaml          (about 7 min on 2 cores; 4.1 GB of disk)
workdir: ../../work/scale_stream_101
threads: 2
objects: {source: procedural, kinds: [mug, bottle, bowl], count: 34, segments: 16}
stages:
  ingest: {}
  sample_grasps: {candidates: 16}
  relabel: {grasps: sample_grasps}
  filter: {}
  queries: {count: 1000000, positives: relabel}
  train: {batch_size: 256, steps: 400, checkpoint_every: 1000, log_every: 100, validate_every: 400,
          memory_budget_mb: 512}
