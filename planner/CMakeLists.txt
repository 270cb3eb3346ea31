# Reads the exported field and evaluates it for planning (level-set and trajectory optimisation
# arrive with their issues).
ngdf_add_library(ngdf_planner
  SOURCES grasp_field.cc levelset.cc
  PUBLIC_DEPS ngdf_models ngdf_core
  PRIVATE_DEPS ngdf_trainer)
