# Every third-party dependency is found here, once. scripts/install_deps.sh installs the
# Debian packages that provide them. Heavy libraries are linked PRIVATE by the one module
# that wraps each, so their headers never reach widely included headers.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
find_package(tinyxml2 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)

# OpenCV: only core, imgproc and imgcodecs. Their Debian -dev packages carry no CMake config
# (that comes with the full libopencv-dev and every module), so find them directly.
find_path(OpenCV_INCLUDE_DIRS opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
set(OpenCV_LIBS "")
foreach(component core imgproc imgcodecs)
  find_library(OpenCV_${component}_LIBRARY opencv_${component} REQUIRED)
  list(APPEND OpenCV_LIBS ${OpenCV_${component}_LIBRARY})
endforeach()

# PCL (perception/'s segmentation and surface files only): its headers and the libraries used,
# found directly, since PCL's CMake config searches for VTK and every module.
find_path(PCL_INCLUDE_DIR pcl/point_types.h PATH_SUFFIXES pcl-1.14 pcl-1.13 pcl-1.12 REQUIRED)
set(PCL_LIBS "")
foreach(component common sample_consensus search kdtree octree filters segmentation features surface registration)
  find_library(PCL_${component}_LIBRARY pcl_${component} REQUIRED)
  list(APPEND PCL_LIBS ${PCL_${component}_LIBRARY})
endforeach()
find_library(FLANN_CPP_LIBRARY flann_cpp REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)
list(APPEND PCL_LIBS ${FLANN_CPP_LIBRARY} ${LZ4_LIBRARY})

# SuiteSparse's CHOLMOD (perception/'s mesh fairing, through Eigen's CholmodSupport).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)

find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
add_library(ngdf_xxhash INTERFACE)
target_include_directories(ngdf_xxhash INTERFACE $<BUILD_INTERFACE:${XXHASH_INCLUDE_DIR}>)
target_link_libraries(ngdf_xxhash INTERFACE ${XXHASH_LIBRARY})

add_library(ngdf_hdf5 INTERFACE)
target_include_directories(ngdf_hdf5 INTERFACE $<BUILD_INTERFACE:${HDF5_INCLUDE_DIRS}>)
target_link_libraries(ngdf_hdf5 INTERFACE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(ngdf_hdf5 INTERFACE ${HDF5_DEFINITIONS})

# MPI (optional): data-parallel training (distributed/communicator.cc, the only file that includes
# mpi.h). Without it the build works and an MPI launch of several ranks is refused.
add_library(ngdf_mpi INTERFACE)
set(NGDF_HAVE_MPI OFF)
if(NGDF_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX TRUE)  # MPI's C interface from C++: no deprecated C++ bindings
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(NGDF_HAVE_MPI ON)
    target_link_libraries(ngdf_mpi INTERFACE MPI::MPI_CXX)
  endif()
endif()
message(STATUS "ngdf: MPI data-parallel training: ${NGDF_HAVE_MPI}")

# The link-only wrappers above travel with the installed static libraries.
install(TARGETS ngdf_hdf5 ngdf_xxhash ngdf_mpi EXPORT ngdfTargets)

if(NGDF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()

# The Python module (python/): pybind11 and numpy from Debian, for Debian's own python3.
if(NGDF_BUILD_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
endif()
if(NGDF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
