# Captured clouds and depth images in (OpenCV for PNG), segmentation and surfaces with PCL, mesh
# solves with CHOLMOD (surface.cc only). OpenCV and PCL
# stay PRIVATE to this module, and only pcl_kernels.cc includes PCL: it is compiled for baseline
# x86-64, as Debian's PCL is (pcl_kernels.h says why); GCC 12 warns falsely on array bounds inside
# Eigen's Umeyama as PCL's ICP inlines it. EIGEN_MALLOC_ALREADY_ALIGNED=1 is what Eigen decides for
# that library (glibc's malloc, 16-byte alignment) but not under AddressSanitizer, where Eigen
# falls back to its offset-storing aligned malloc: PCL's inline destructors then freed memory
# the library had allocated with plain malloc (a heap-buffer-overflow in every ASan perception
# test). Fixing it keeps PCL's inline code and the library on one allocator in every build.
ngdf_add_library(ngdf_perception
  SOURCES depth_image.cc segmentation.cc surface.cc capture.cc pcl_kernels.cc
  PUBLIC_DEPS ngdf_io
  PRIVATE_DEPS ${OpenCV_LIBS} ${PCL_LIBS} ${CHOLMOD_LIBRARY} nlohmann_json::nlohmann_json)
target_include_directories(ngdf_perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIR} ${CHOLMOD_INCLUDE_DIR})
set_source_files_properties(pcl_kernels.cc PROPERTIES COMPILE_OPTIONS "-march=x86-64;-mtune=generic;-Wno-array-bounds"
                            COMPILE_DEFINITIONS EIGEN_MALLOC_ALREADY_ALIGNED=1)
