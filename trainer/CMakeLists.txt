# Samplers, optimisers, the training loop and checkpoints land with the trainer issue.
add_library(ngdf_trainer INTERFACE)
target_include_directories(ngdf_trainer INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ngdf_trainer INTERFACE ngdf_models ngdf_pipeline)
