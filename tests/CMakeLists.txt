add_library(ngdf_test_util STATIC test_util.cc)
target_include_directories(ngdf_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ngdf_test_util PUBLIC ngdf_stages ngdf_core)
target_compile_definitions(ngdf_test_util PRIVATE
  NGDF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NGDF_BINARY_DIR="${PROJECT_BINARY_DIR}")

ngdf_add_test(core_test
  SOURCES core/geometry_test.cc core/control_points_test.cc core/mesh_test.cc core/hdf5_test.cc
          core/infrastructure_test.cc
  DEPS ngdf_test_util ngdf_core LABELS unit)
ngdf_add_test(pipeline_test
  SOURCES pipeline/options_test.cc pipeline/runner_test.cc
  DEPS ngdf_test_util ngdf_pipeline LABELS unit)
ngdf_add_test(stages_test
  SOURCES stages/ingest_test.cc stages/procedural_shapes_test.cc stages/render_test.cc stages/queries_test.cc stages/relabel_test.cc stages/filter_test.cc
  DEPS ngdf_test_util ngdf_stages LABELS unit)
ngdf_add_test(integration_test
  SOURCES integration/cli_test.cc
  DEPS ngdf_test_util ngdf_planner ngdf_trainer ngdf_core LABELS integration)
add_dependencies(integration_test ngdf)
ngdf_add_test(models_test
  SOURCES models/mlp_test.cc models/vn_test.cc
  DEPS ngdf_test_util ngdf_models ngdf_trainer LABELS unit)
ngdf_add_test(trainer_test
  SOURCES trainer/trainer_test.cc trainer/pretrain_test.cc
  DEPS ngdf_test_util ngdf_trainer ngdf_planner ngdf_stages LABELS unit)
ngdf_add_test(planner_test
  SOURCES planner/levelset_test.cc
  DEPS ngdf_test_util ngdf_planner LABELS unit)
