# The shared ACRONYM objects (Bottle, Bowl, Mug), or any ACRONYM-layout folder:
#   build/apps/ngdf run recipes/acronym.yaml --set objects.root=/data/acronym
name: acronym
workdir: ../work/acronym
seed: 0
threads: 0

objects:
  source: acronym
  root: ../../shared/data/acronym   # holds grasps/*.h5 and meshes/<Category>/<id>.obj
  categories: [Bottle, Bowl, Mug]
  include: ["*"]                     # globs on the grasp file's stem

stages:
  ingest:
    require_watertight: false        # ShapeNetSem meshes are often open; reported, not fatal
  relabel:                           # Bullet shake test of all 2000 grasps per object
    finger_force_n: 250
    checkpoint_every: 400            # partial saves inside an object
  filter:
    max_cosine: -0.98                # positives whose pad contact normals oppose
  render:
    clouds_per_object: 100           # 4 views merged, farthest point sampled
    points: 1500
  queries:
    count: 1000000                   # query poses per object, uniform in a 0.5 m ball
    radius_m: 0.5
    symmetric: true                  # a grasp and its half turn about z are one grasp
    positives: source                # FleX labels; relabel or filter once Bullet agrees with FleX (docs/experiments/data.md)
