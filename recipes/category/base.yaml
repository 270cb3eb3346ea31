# The shared settings of the category fields (recipes/category/{bottle,bowl,mug}.yaml): one field trained
# on the shared ACRONYM objects of a category except four held out, the category's Table I object
# and three more, and evaluated with the Table I protocol on each held-out object (objects the
# encoder's pretraining and the field's training never saw). The per-object recipe
# (recipes/perobj/base.yaml) under it: Bullet relabel, contact filter, 100 clouds, the 8 x 512
# field in the cloud frame with the object's axes and cached latents, 50 level-set descents with
# the clearance term and the shake test. Differences from it:
#   - an encoder pretrained on the training objects' clouds only, small enough to train 12x
#     faster than NDF's (hidden 32, 64 latent 3-vectors, 3 blocks; docs/experiments/encoder.md "Shape encoder");
#   - 300,000 queries per object (instead of 1M) and one epoch over all of them, a cosine rate;
#   - the positives are every grasp that holds in the Bullet shake test (the per-object recipe's
#     no-filter switch): with the contact filter the bottle field reached 0.68 on the held-out
#     Table I bottle, without it 0.84 (docs/experiments/category.md "Category fields"); the robust filter of
#     recipes/table1/base.yaml would be 8 more shake tests per positive of every training object.
base: ../perobj/base.yaml
stages:
  queries:
    count: 300000
    positives: relabel
  pretrain:
    hidden: 32
    latent_channels: 64
    encoder_blocks: 3
    decoder_width: 128
    decoder_blocks: 3
    batch_size: 16
    epochs: 20
    learning_rate: 0.001
    learning_rate_schedule: cosine
    clouds_per_object: 80            # the training clouds of each training object
    checkpoint_every: 100
    log_every: 10
  train:
    latent_dim: 192                  # 64 x 3
    epochs: 1
    learning_rate_schedule: cosine
    checkpoint_every: 10000
    log_every: 2000
  levelset:
    clearance_weight: 100
