ngdf_add_library(ngdf_apps
  SOURCES inspect.cc capture.cc eval_encoder.cc
  PUBLIC_DEPS ngdf_viz ngdf_plot ngdf_planner ngdf_physics ngdf_stages ngdf_trainer ngdf_perception ngdf_pipeline ngdf_io ngdf_distributed)

add_executable(ngdf main.cc)
target_link_libraries(ngdf PRIVATE ngdf_apps ngdf_stages ngdf_trainer ngdf_pipeline ngdf_io ngdf_distributed)
install(TARGETS ngdf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
