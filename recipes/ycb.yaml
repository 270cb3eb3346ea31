# Bare meshes without grasps: the shared YCB mug, bowl and mustard bottle (in metres). Antipodal
# candidates are sampled, shake-tested in Bullet and filtered by their contact normals.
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
  sample_grasps:
    candidates: 2000
  relabel:
    grasps: sample_grasps
  filter:
    max_cosine: -0.98
