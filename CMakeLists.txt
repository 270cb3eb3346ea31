cmake_minimum_required(VERSION 3.22)
project(ngdf VERSION 0.3.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NGDF_BUILD_TESTS "Build the gtest suite" ON)
option(NGDF_BUILD_BENCHMARKS "Build the benchmarks under bench/" OFF)
option(NGDF_BUILD_PYTHON "Build the ngdf Python module (pybind11)" ON)
option(NGDF_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(NGDF_WITH_MPI "Data-parallel training over MPI when an MPI library (libopenmpi-dev) is found" ON)
option(NGDF_BUILD_FUZZERS "Build the libFuzzer targets under tests/fuzz (clang only; scripts/fuzz.sh)" OFF)
option(NGDF_NATIVE_ARCH "Compile with -march=native (the network's GEMMs need AVX2/AVX-512; turn off for portable binaries)" ON)
set(NGDF_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address' (address+undefined) or 'thread'")
set_property(CACHE NGDF_SANITIZE PROPERTY STRINGS "" address thread)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Hidden symbols everywhere: a binary would otherwise export its own (AVX-512) instantiations of
# Eigen templates that Debian's shared PCL libraries (baseline x86-64) also use, and the dynamic
# linker would bind PCL's calls to them; their aligned allocations differ (perception/pcl_kernels.h).
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(NgdfOptions)
include(Dependencies)
include(NgdfHelpers)

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(distributed)
add_subdirectory(rendering)
add_subdirectory(pipeline)
add_subdirectory(robot)
add_subdirectory(physics)
add_subdirectory(models)
add_subdirectory(field)
add_subdirectory(trainer)
add_subdirectory(planner)
add_subdirectory(stages)
add_subdirectory(viz)
add_subdirectory(perception)
add_subdirectory(apps)
if(NGDF_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The installed package: headers, static libraries, the ngdf binary, and a CMake config so that
# find_package(ngdf) gives ngdf::core, ngdf::field, ngdf::planner and the rest.
include(CMakePackageConfigHelpers)
install(EXPORT ngdfTargets NAMESPACE ngdf:: DESTINATION ${NGDF_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/ngdfConfig.cmake.in ${PROJECT_BINARY_DIR}/ngdfConfig.cmake
                              INSTALL_DESTINATION ${NGDF_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ngdfConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ngdfConfig.cmake ${PROJECT_BINARY_DIR}/ngdfConfigVersion.cmake
        DESTINATION ${NGDF_INSTALL_CMAKEDIR})
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/ngdf)

if(NGDF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(NGDF_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(NGDF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
