# The demo: procedural mugs, bottles and bowls, no download. Run with scripts/demo.sh, or
#   build/apps/ngdf run recipes/demo.yaml
# Every path is relative to this file. Any key can be overridden: --set stages.ingest.max_grasps=10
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
  render:
    clouds_per_object: 10      # 100 for real datasets
    points: 1500
