# The network layers (Linear, ReLU, Softplus, VN layers) land with the trainer and encoder issues.
# Until then the module is an empty interface library so the layout and link graph are fixed.
add_library(ngdf_models INTERFACE)
target_include_directories(ngdf_models INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ngdf_models INTERFACE ngdf_core)
