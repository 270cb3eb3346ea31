# A field for the shared mustard capture (docs/experiments/captures.md, "Captured clouds"): the planner's
# protocol (recipes/table2/latent_fit_base.yaml: the Table I settings, a 60-epoch encoder, the frame read from the
# latent, augmentation 0.7) on the YCB mustard bottle's bare mesh, with grasps sampled and
# shake-tested as recipes/ycb.yaml does, and clouds rendered from one camera, as a capture sees
# its object. Then:
#   build/apps/ngdf run recipes/capture/mustard.yaml
#   build/apps/ngdf perceive ../shared/data/real-captures/mustard_depth.npy --out work/capture_mustard/capture \
#       --reference-mesh ../shared/data/ycb/mustard_bottle/textured.obj
#   build/apps/ngdf plan --capture work/capture_mustard/capture --model work/capture_mustard/export/ngdf_model.h5
base: ../table2/latent_fit_base.yaml
name: capture_mustard
workdir: ../../work/capture_mustard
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
  plan:
    variants: [ngdf, o1, no_adam, no_initial_ik]
