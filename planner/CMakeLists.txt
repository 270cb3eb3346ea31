# Reads the exported field (through field/, never the trainer) and evaluates it for planning;
# the reach-and-grasp trajectory optimiser on robot/.
ngdf_add_library(ngdf_planner
  SOURCES grasp_field.cc grasp_planner.cc levelset.cc observation.cc reach_grasp.cc trajectory_optimizer.cc
  PUBLIC_DEPS ngdf_field ngdf_models ngdf_robot ngdf_io)
