# The mug category field on the shipped shape encoder (models/pretrained/vn_encoder.h5, made by
# recipes/pretrain/encoder.yaml; models/pretrained/README.md): the latents and the network frame
# come from that encoder (stages.embed.encoder; cloud_axes: frame_head, the encoder's two
# equivariant directions: z the mug's axis, x toward its handle), so the field needs no hand-made
# frame. Settings otherwise recipes/category/mug_canonical.yaml's (the handle turned to +x at
# ingest, clouds from the encoder's camera rig), with no pretraining of its own.
# Split, fixed before the first run: the encoder's own. The field trains on the 26 mugs the
# encoder trained on and is evaluated on the encoder's 5 held-out mugs; the headline counts the 4
# of them whose mesh no training object shares (Mug_10f6..._0.000268 is the mesh of the training
# mug Mug_10f6..._0.000286 at another scale: reported apart).
#   build/apps/ngdf run recipes/category/mug_frame_head.yaml
base: mug_canonical.yaml
name: category_mug_frame_head
workdir: ../../work/category_mug_frame_head
stages:
  render:
    camera_rig: uniform              # the encoder's cameras (no scale augmentation: grasps keep their size)
  occupancy: false
  pretrain: false
  embed:
    encoder: ../../models/pretrained/vn_encoder.h5
  train:
    cloud_axes: frame_head
    latent_dim: 384                  # the encoder's 128 latent 3-vectors
    steps: 232000                    # two epochs; chosen after 58,000 (mug.yaml's) gave 0.548 (docs/experiments/category.md)
    objects:
      - Mug_10f6e09036350e92b3f21f1137c3c347_0.00028563716822276134
      - Mug_128ecbc10df5b05d96eaf1340564a4de_0.0013421115752322193
      - Mug_159e56c18906830278d8f8c02c47cde0_0.02613657211507507
      - Mug_187859d3c3a2fd23f54e1b6f41fdd78a_0.025693213682502512
      - Mug_23fb2a2231263e261a9ac99425d3b306_0.0004178787993398171
      - Mug_24651c3767aa5089e19f4cee87249aca_0.00027433266588554995
      - Mug_37f56901a07da69dac6b8e58caf61f95_0.016879079015257148
      - Mug_40f9a6cc6b2c3b3a78060a3a3a55e18f_0.0006674992015899916
      - Mug_414772162ef70ec29109ad7f9c200d62_0.000940948999408272
      - Mug_46ed9dad0440c043d33646b0990bb4a_0.0011089042331559266
      - Mug_547b3284875a6ce535deb3b0c692a2a_0.02991094626916992
      - Mug_57f73714cbc425e44ae022a8f6e258a7_0.025017634476699264
      - Mug_5b515d0b0c6740d5c5fe7f65b41f3b19_0.016545947701934367
      - Mug_62634df2ad8f19b87d1b7935311a2ed0_0.02439438710115097
      - Mug_71995893d717598c9de7b195ccfa970_0.0007342507232451631
      - Mug_7223820f07fd6b55e453535335057818_0.02115066712264872
      - Mug_85d5e7be548357baee0fa456543b8166_0.016559998989885954
      - Mug_b88bcf33f25c6cb15b4f129f868dedb_0.018975946878272806
      - Mug_ba10400c108e5c3f54e1b6f41fdd78a_0.01695507616001961
      - Mug_c51b79493419eccdc1584fff35347dc6_0.014195431896740591
      - Mug_d309d5f8038df4121198791a5b8655c_0.0006966963658794552
      - Mug_d75af64aa166c24eacbe2257d0988c9c_0.0010000590907862997
      - Mug_df026976dc03197213ac44947b92716e_0.0010605096520320866
      - Mug_e79d807e1093c6174e716404e6ec3a5f_0.027416889448829376
      - Mug_ea33ad442b032208d778b73d04298f62_0.016870897276377337
      - Mug_f1c5b9bb744afd96d6e1954365b10b52_0.022876206873769147
  levelset:
    objects:
      - Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903
      - Mug_1ea9ea99ac8ed233bf355ac8109b9988_0.00016407252808445613
      - Mug_b7841572364fd9ce1249ffc39a0c3c0b_0.0003944227048461527
      - Mug_cf777e14ca2c7a19b4aad3cc5ce7ee8_0.0014629281758254072
      - Mug_d0a3fdd33c7e1eb040bc4e38b9ba163e_0.000838958303236852
