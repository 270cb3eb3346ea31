# The version header is rewritten at every build (cmake/GitVersion.cmake), not only at configure
# time, so the stamp in logs and manifests names the commit that was built.
set(NGDF_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/ngdf_git_version.h)
add_custom_target(ngdf_git_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${NGDF_VERSION_HEADER} -P ${PROJECT_SOURCE_DIR}/cmake/GitVersion.cmake
  BYPRODUCTS ${NGDF_VERSION_HEADER}
  COMMENT "" VERBATIM)

# What every layer needs: errors, logging, strings, hashing, threads, seeded random numbers, the
# allocator's statistics, progress, the version, enum names and atomic file writes.
ngdf_add_library(ngdf_core
  SOURCES allocator.cc atomic_file.cc error.cc hash.cc log.cc progress.cc strings.cc thread_pool.cc version.cc
  PUBLIC_DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS ngdf_xxhash)
add_dependencies(ngdf_core ngdf_git_version)
set_source_files_properties(version.cc PROPERTIES INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated
  OBJECT_DEPENDS ${NGDF_VERSION_HEADER})
