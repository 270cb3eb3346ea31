# Bare meshes without grasps: the shared YCB mug, bowl and mustard bottle (in metres).
name: ycb
workdir: ../work/ycb
seed: 0
threads: 0

objects:
  source: meshes
  root: ../../shared/data/ycb
  pattern: "*/textured.obj"
  id_from: folder
  scale: 1.0
  mass_file: ../../shared/data/ycb/ycb_mass.json

stages:
  ingest: {}
