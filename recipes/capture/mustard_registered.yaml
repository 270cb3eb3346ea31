# A field for the shared mustard capture in the object's axes, planned with the object's pose
# read from the capture by registering the YCB mesh to the segmented cloud (docs/experiments/captures.md,
# "Captured clouds"). The Table I protocol (recipes/table1/base.yaml: object axes, robust filter,
# cosine rate, three members) on the YCB mustard bottle's bare mesh, with grasps sampled and
# shake-tested as recipes/ycb.yaml does, and clouds rendered from one camera, as a capture sees
# its object. Then:
#   build/apps/ngdf run recipes/capture/mustard_registered.yaml
#   build/apps/ngdf perceive ../shared/data/real-captures/mustard_depth.npy --out work/capture_mustard_registered/capture \
#       --reference-mesh ../shared/data/ycb/mustard_bottle/textured.obj
#   build/apps/ngdf plan --capture work/capture_mustard_registered/capture --registered-pose \
#       --model work/capture_mustard_registered/export/ngdf_model.h5
base: ../table1/base.yaml
name: capture_mustard_registered
workdir: ../../work/capture_mustard_registered
objects:
  source: meshes
  root: ../../../shared/data/ycb
  pattern: "mustard_bottle/textured.obj"
  id_from: folder
  scale: 1.0
  mass_file: ../../../shared/data/ycb/ycb_mass.json
stages:
  sample_grasps:
    candidates: 2000
  relabel:
    grasps: sample_grasps
  render:
    camera_yaws_deg: [45]            # one view, as a capture
