# The planner's fields in a frame fitted to the cloud's own geometry (Table II's NGDF row: the
# field sees only the cloud). The Table I protocol (recipes/table1/base.yaml: robust filter, clearance
# term, cosine rate, an ensemble of three), whose network axes are those of the cloud as a
# surface of revolution (cloud_axes: revolution: z the axis that the points' normal lines meet,
# away from the closed end; x toward the farthest part, a mug's handle). The frame needs no
# object pose and turns with the cloud, so the original's rotation augmentation (0.7) cancels.
# The encoder is the per-object recipe's (6 epochs of pretraining): the frame is not read from
# the latent.
# Two departures from the original's planner: the fingers count in the obstacle cost (OMG leaves
# them out), with a short reach (0.05 m instead of 0.2) and not in the last 5 waypoints (the
# final approach, where they must reach around the object); without it, 17-19 of 30 mug
# approaches touched the floating mug with a finger (docs/experiments/table2.md). And the plan
# ends with O1's straight approach (standoff_approach: IK at five standoffs behind the field's
# final grasp, 100 more steps with them held), which kept more fingers off the mug.
# One from the original's execution check: the fingers are coupled (mirrored about the
# palm, as the Franka hand's one motor drives them; the original moves them independently). Two
# independent force-limited finger motors leave the finger pair free to slide along the closing
# axis, and a held, weightless object sloshed with it by up to 1.5 cm while the hand stood still.
# recipes/table2/{bottle,bowl,mug}.yaml add the object and the known-axes oracle.
base: ../table1/base.yaml
stages:
  train:
    cloud_axes: revolution
    rotation_augmentation: 0.7
  plan:                              # Table II: 30 orientations
    trials: 30
    variants: [ngdf, ngdf_known_axes, o1, no_adam, no_initial_ik]
    finger_collisions: true
    finger_free_waypoints: 5
    finger_epsilon_m: 0.05
    coupled_fingers: true
    standoff_approach: true
