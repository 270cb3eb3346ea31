# Physics on Bullet (PRIVATE to this module): the object's collision shell, the shake test on a
# floating hand or on the Panda (a Featherstone btMultiBody from robot/), the execution check.
ngdf_add_library(ngdf_physics
  SOURCES arm_shake.cc mesh_queries.cc shake.cc voxel_shell.cc
  PUBLIC_DEPS ngdf_core ngdf_robot
  PRIVATE_DEPS PkgConfig::BULLET)
