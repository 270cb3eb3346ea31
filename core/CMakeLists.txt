# The version header is rewritten at every build (cmake/GitVersion.cmake), not only at configure
# time, so the stamp in logs and manifests names the commit that was built.
set(NGDF_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/ngdf_git_version.h)
add_custom_target(ngdf_git_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${NGDF_VERSION_HEADER} -P ${PROJECT_SOURCE_DIR}/cmake/GitVersion.cmake
  BYPRODUCTS ${NGDF_VERSION_HEADER}
  COMMENT "" VERBATIM)

ngdf_add_library(ngdf_core
  SOURCES
    acronym_file.cc atomic_file.cc communicator.cc workspace_lock.cc clouds_file.cc control_points.cc error.cc farthest_point_sampling.cc geometry.cc grasps_file.cc
    depth_render.cc gripper.cc hash.cc hdf5_file.cc labels_file.cc point_cloud_io.cc point_cloud_read.cc
    log.cc mesh.cc mesh_io.cc nearest_grasp.cc object_file.cc occupancy_file.cc allocator.cc latents_file.cc queries_file.cc progress.cc strings.cc thread_pool.cc version.cc
  PUBLIC_DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS assimp::assimp ngdf_hdf5 ngdf_xxhash ngdf_mpi)
add_dependencies(ngdf_core ngdf_git_version)
set_source_files_properties(version.cc PROPERTIES INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated
  OBJECT_DEPENDS ${NGDF_VERSION_HEADER})
if(NGDF_HAVE_MPI)
  set_source_files_properties(communicator.cc PROPERTIES COMPILE_DEFINITIONS NGDF_HAVE_MPI=1)
endif()
