# The planner's fields in a frame fitted to the cloud's own geometry (Table II's NGDF row: the
# field sees only the cloud). The Table I protocol (table1_base.yaml: robust filter, clearance
# term, cosine rate) with one member, whose network axes are those of the cloud as a surface of
# revolution (cloud_axes: revolution: z the axis that the points' normal lines meet, away from
# the closed end; x toward the farthest part, a mug's handle). The frame needs no object pose and
# turns with the cloud, so the original's rotation augmentation (0.7) cancels. The encoder is the
# per-object recipe's (6 epochs of pretraining): the frame is not read from the latent.
# plan_revolution_{bottle,bowl,mug}.yaml add the object and the known-axes oracle.
base: table1_base.yaml
stages:
  train:
    cloud_axes: revolution
    rotation_augmentation: 0.7
    ensemble: 1
  plan:                              # Table II: 30 orientations
    trials: 30
    variants: [ngdf, ngdf_known_axes, o1]
