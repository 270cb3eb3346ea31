# Which shared ACRONYM mug has grasps that survive small offsets in our Bullet shake test?
# Relabel and the filter with its robustness test, for every shared mug; nothing after the filter.
#   build/apps/ngdf run recipes/perobj/screen_mugs.yaml --only ingest,relabel,filter
#   build/apps/ngdf inspect work/screen_mugs/filter/manifest.json
# The level-set evaluation's mug (recipes/perobj/mug.yaml) is the one with the most
# positives kept by the robustness test; docs/experiments/table1.md ("Level-set evaluation") has the table.
name: screen_mugs
workdir: ../../work/screen_mugs
seed: 0
threads: 0

objects:
  source: acronym
  root: ../../../shared/data/acronym
  categories: [Mug]
  include: ["*"]

stages:
  ingest:
    require_watertight: false
  relabel: {}                        # the Bullet shake test of all 2000 grasps per object
  filter:
    max_cosine: -0.98
    robust_offsets: 8                # 8 offset copies per positive (2.5 mm, 0.025 rad)
    robust_min_held: 0.875           # kept when at least 7 of 8 hold
