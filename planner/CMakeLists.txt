# Reads the exported field (through field/, never the trainer) and evaluates it for planning.
ngdf_add_library(ngdf_planner
  SOURCES grasp_field.cc levelset.cc observation.cc
  PUBLIC_DEPS ngdf_field ngdf_models ngdf_core)
