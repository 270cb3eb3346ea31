add_library(ngdf_test_util STATIC test_util.cc)
target_include_directories(ngdf_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ngdf_test_util PUBLIC ngdf_stages ngdf_io ngdf_distributed)
target_compile_definitions(ngdf_test_util PRIVATE
  NGDF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NGDF_BINARY_DIR="${PROJECT_BINARY_DIR}")

ngdf_add_test(perception_test
  SOURCES perception/depth_image_test.cc perception/segmentation_test.cc perception/surface_test.cc
          perception/capture_test.cc
  DEPS ngdf_test_util ngdf_perception ngdf_planner ${OpenCV_LIBS} LABELS unit)
target_include_directories(perception_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
ngdf_add_test(core_test
  SOURCES core/infrastructure_test.cc
  DEPS ngdf_test_util ngdf_core LABELS unit)
ngdf_add_test(geometry_test
  SOURCES geometry/geometry_test.cc geometry/control_points_test.cc geometry/depth_render_test.cc geometry/mesh_test.cc
          geometry/procedural_shapes_test.cc
  DEPS ngdf_test_util ngdf_geometry LABELS unit)
ngdf_add_test(io_test
  SOURCES io/hdf5_test.cc io/point_cloud_io_test.cc
  DEPS ngdf_test_util ngdf_io ngdf_hdf5 LABELS unit)
ngdf_add_test(pipeline_test
  SOURCES pipeline/options_test.cc pipeline/runner_test.cc pipeline/runner_workspace_test.cc
  DEPS ngdf_test_util ngdf_pipeline LABELS unit)
ngdf_add_test(stages_test
  SOURCES stages/checkpoint_folder_test.cc stages/ingest_test.cc stages/render_test.cc stages/queries_test.cc stages/relabel_test.cc stages/filter_test.cc
  DEPS ngdf_test_util ngdf_stages LABELS unit)
ngdf_add_test(integration_test
  SOURCES integration/cli_test.cc integration/cli_training_test.cc integration/cli_plan_test.cc integration/hostile_input_test.cc integration/eval_encoder_test.cc
  DEPS ngdf_test_util ngdf_planner ngdf_trainer ngdf_perception ngdf_io ngdf_distributed LABELS integration)
add_dependencies(integration_test ngdf)
ngdf_add_test(stage_harness_test
  SOURCES integration/stage_harness_test.cc
  DEPS ngdf_test_util ngdf_stages ngdf_pipeline ngdf_io ngdf_distributed LABELS integration)
add_dependencies(stage_harness_test ngdf)
ngdf_add_test(models_test
  SOURCES models/mlp_test.cc models/vn_test.cc
  DEPS ngdf_test_util ngdf_models ngdf_trainer LABELS unit)
ngdf_add_test(trainer_test
  SOURCES trainer/trainer_test.cc trainer/training_set_test.cc trainer/pretrain_test.cc trainer/data_parallel_test.cc
  DEPS ngdf_test_util ngdf_trainer ngdf_planner ngdf_stages LABELS unit)
ngdf_add_test(planner_test
  SOURCES planner/grasp_planner_test.cc planner/levelset_test.cc planner/sdf_grid_test.cc planner/trajectory_test.cc
          planner/reach_grasp_test.cc
  DEPS ngdf_test_util ngdf_planner ngdf_stages LABELS unit)

# The exported-field probe, the installed-package consumer test and the Python module's test.
add_executable(field_probe tools/field_probe.cc)
target_link_libraries(field_probe PRIVATE ngdf_planner ngdf_trainer ngdf_field)
# How well a workdir's latents fix each object axis (latent_fit readouts; docs/experiments/table2.md).
add_executable(frame_probe tools/frame_probe.cc)
target_link_libraries(frame_probe PRIVATE ngdf_field)
# A sanitizer build's static libraries need the sanitizer runtime in whatever links them (the
# consumer project) or loads them (the Python interpreter), so those two tests need a plain build.
if(NGDF_SANITIZE STREQUAL "")
add_test(NAME InstalledPackage.ConsumerProjectMatchesTheInTreeBuild
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(InstalledPackage.ConsumerProjectMatchesTheInTreeBuild PROPERTIES LABELS integration
                     PASS_REGULAR_EXPRESSION "1 passed, 0 failed")
# Every library and the ngdf binary must be built before the install runs.
add_dependencies(field_probe ngdf)
if(NGDF_BUILD_PYTHON)
  add_dependencies(field_probe ngdf_python)
  add_test(NAME Python.FieldMatchesThePlanner
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_field.py ${PROJECT_BINARY_DIR})
  set_tests_properties(Python.FieldMatchesThePlanner PROPERTIES LABELS unit
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
endif()
endif()

# docs/stages.md is `ngdf stages` verbatim (scripts/stages_doc.sh writes it).
add_test(NAME Docs.StagesReferenceMatchesTheBuild
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/stages_doc.sh --check $<TARGET_FILE:ngdf>)
set_tests_properties(Docs.StagesReferenceMatchesTheBuild PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "1 passed, 0 failed")
# Every command README.md and docs/results.md print names recipes, scripts, subcommands, flags
# and --set keys that exist (tests/docs/doc_commands.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME Docs.CommandsNameWhatExists
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/doc_commands.py ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:ngdf>)
  set_tests_properties(Docs.CommandsNameWhatExists PROPERTIES LABELS unit)
  # Every shipped recipe resolves, names other workdirs only through `upstream:`, and is in
  # recipes/README.md's table (tests/docs/recipes_check.py).
  add_test(NAME Docs.RecipesResolveAndAreListed
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/recipes_check.py ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:ngdf>)
  set_tests_properties(Docs.RecipesResolveAndAreListed PROPERTIES LABELS unit)
  # Includes point to the folder itself or below it; stage headers stay inside stages/ (and the
  # command table); files stay under 600 lines but for the listed debts (tests/house/layers.py).
  add_test(NAME House.IncludesPointDownward
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/house/layers.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(House.IncludesPointDownward PROPERTIES LABELS unit)
endif()
ngdf_add_test(robot_test
  SOURCES robot/robot_test.cc
  DEPS ngdf_robot LABELS unit)
ngdf_add_test(physics_test
  SOURCES physics/execution_test.cc physics/arm_shake_test.cc
  DEPS ngdf_test_util ngdf_physics LABELS unit)

# The fuzz targets' seed corpus, replayed through each target (tests/fuzz).
add_subdirectory(fuzz)
# Segmentation of captures against their own object clouds (docs/experiments/captures.md, "Captured clouds").
add_executable(capture_probe tools/capture_probe.cc)
target_link_libraries(capture_probe PRIVATE ngdf_perception ngdf_io ngdf_distributed)
# A synthetic capture of an ingested object on a table, with its true mesh (docs/experiments/captures.md).
# Segmentation with the default options on synthetic tabletop scenes with a depth camera's errors
# (docs/experiments/captures.md).
add_executable(segment_scenes tools/segment_scenes.cc)
target_link_libraries(segment_scenes PRIVATE ngdf_test_util ngdf_perception ngdf_io ngdf_distributed)
add_executable(render_capture tools/render_capture.cc)
target_link_libraries(render_capture PRIVATE ngdf_test_util ngdf_io ngdf_distributed)
