# The mug category field of recipes/category/mug.yaml with one frame for the category: the ingest stage
# turns each mug about its z axis so that its handle (the surface's farthest part from the mug's
# axis) lies along +x (stages.ingest.canonical_turn). ACRONYM's mugs face +x, -x, +y or -y in
# their own axes, so without it the field cannot tell from a small latent where a handle is. The
# held-out mugs are turned the same way; the level-set evaluation knows their canonical axes.
#   build/apps/ngdf run recipes/category/mug_canonical.yaml
base: mug.yaml
name: category_mug_canonical
workdir: ../../work/category_mug_canonical
stages:
  ingest:
    canonical_turn: farthest_along_x
