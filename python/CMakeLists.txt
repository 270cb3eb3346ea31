# The `ngdf` Python module: load exported fields, embed clouds, distances and pose gradients for
# batches of poses as numpy arrays. Built into <build>/python/ (PYTHONPATH=<build>/python).
pybind11_add_module(ngdf_python MODULE NO_EXTRAS ngdf_module.cc read_file.cc)
set_target_properties(ngdf_python PROPERTIES OUTPUT_NAME ngdf LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(ngdf_python PRIVATE ngdf_planner ngdf_trainer ngdf_perception ngdf_field ngdf_io)
