# Simulated sensing: partial clouds of a mesh as depth cameras see it (the render stage's library).
ngdf_add_library(ngdf_rendering
  SOURCES cloud_render.cc
  PUBLIC_DEPS ngdf_io)
