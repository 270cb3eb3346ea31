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
