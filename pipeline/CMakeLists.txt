ngdf_add_library(ngdf_pipeline
  SOURCES manifest.cc options.cc recipe.cc runner.cc runner_status.cc stage.cc workspace_lock.cc
  PUBLIC_DEPS ngdf_core yaml-cpp nlohmann_json::nlohmann_json)
