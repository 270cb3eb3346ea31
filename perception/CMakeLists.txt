# Captured clouds and depth images in (OpenCV for PNG, PRIVATE to this module).
ngdf_add_library(ngdf_perception
  SOURCES depth_image.cc
  PUBLIC_DEPS ngdf_core
  PRIVATE_DEPS ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(ngdf_perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
