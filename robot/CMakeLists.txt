# The robot: a URDF reader (tinyxml2, PRIVATE), kinematics with a constant model and per-thread
# data, inverse kinematics with joint limits, and the Panda description compiled in.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/panda.urdf NGDF_PANDA_URDF_TEXT)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/panda_urdf.cc.in ${CMAKE_CURRENT_BINARY_DIR}/panda_urdf.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS panda.urdf)
ngdf_add_library(ngdf_robot
  SOURCES robot_model.cc inverse_kinematics.cc ${CMAKE_CURRENT_BINARY_DIR}/panda_urdf.cc
  PUBLIC_DEPS ngdf_core
  PRIVATE_DEPS tinyxml2::tinyxml2)
install(FILES panda.urdf DESTINATION ${CMAKE_INSTALL_DATADIR}/ngdf/robots)
