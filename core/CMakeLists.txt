execute_process(COMMAND git describe --always --dirty
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE NGDF_GIT_DESCRIBE
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT NGDF_GIT_DESCRIBE)
  set(NGDF_GIT_DESCRIBE "no git")
endif()

ngdf_add_library(ngdf_core
  SOURCES
    acronym_file.cc atomic_file.cc communicator.cc workspace_lock.cc clouds_file.cc control_points.cc error.cc farthest_point_sampling.cc geometry.cc grasps_file.cc
    depth_render.cc gripper.cc hash.cc hdf5_file.cc labels_file.cc point_cloud_io.cc point_cloud_read.cc
    log.cc mesh.cc mesh_io.cc nearest_grasp.cc object_file.cc occupancy_file.cc allocator.cc latents_file.cc queries_file.cc progress.cc strings.cc thread_pool.cc version.cc
  PUBLIC_DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS assimp::assimp ngdf_hdf5 ngdf_xxhash ngdf_mpi)
set_source_files_properties(version.cc PROPERTIES COMPILE_DEFINITIONS
  "NGDF_VERSION_STRING=\"${PROJECT_VERSION} (git ${NGDF_GIT_DESCRIBE})\"")
if(NGDF_HAVE_MPI)
  set_source_files_properties(communicator.cc PROPERTIES COMPILE_DEFINITIONS NGDF_HAVE_MPI=1)
endif()
