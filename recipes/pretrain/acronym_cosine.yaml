# Occupancy pretraining as recipes/pretrain/acronym.yaml, twice as long with a cosine learning
# rate (the schedule from 5e-4 at the first step to 0 after the last), the encoder only:
#   build/apps/ngdf run recipes/pretrain/acronym_cosine.yaml --only ingest,render,occupancy,pretrain
# Per-epoch held-out IoU and BCE: docs/experiments/encoder.md ("Shape encoder").
base: acronym.yaml
name: pretrain_acronym_cosine
workdir: ../../work/pretrain_acronym_cosine
stages:
  pretrain:
    epochs: 16
    learning_rate_schedule: cosine
