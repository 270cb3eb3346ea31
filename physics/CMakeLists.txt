# Physics on Bullet (PRIVATE to this module): the object's collision shell and the shake test.
ngdf_add_library(ngdf_physics
  SOURCES mesh_queries.cc shake_test.cc voxel_shell.cc
  PUBLIC_DEPS ngdf_core
  PRIVATE_DEPS PkgConfig::BULLET)
