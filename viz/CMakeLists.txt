# Images for people (OpenCV, PRIVATE to this module).
ngdf_add_library(ngdf_plot
  SOURCES plot.cc pose_paths.cc reach_picture.cc
  PUBLIC_DEPS ngdf_io
  PRIVATE_DEPS ${OpenCV_LIBS})
target_include_directories(ngdf_plot SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

ngdf_add_library(ngdf_viz
  SOURCES previews.cc
  PUBLIC_DEPS ngdf_io
  PRIVATE_DEPS ${OpenCV_LIBS})
target_include_directories(ngdf_viz SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
