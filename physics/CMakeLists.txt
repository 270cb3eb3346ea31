# Physics on Bullet (PRIVATE to this module): the object's collision shell, the shake test on a
# floating hand or on the Panda (a Featherstone btMultiBody from robot/), the execution check.
ngdf_add_library(ngdf_physics
  SOURCES arm_shake.cc grasp_filter.cc mesh_queries.cc shake.cc voxel_shell.cc
  PUBLIC_DEPS ngdf_geometry ngdf_robot
  PRIVATE_DEPS PkgConfig::BULLET)
