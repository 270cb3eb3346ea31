# Geometry: SE(3) and rotation encodings, triangle meshes, the hand and its control points,
# nearest-grasp search, farthest point sampling, depth rasterising, signed distance grids, and the
# procedural mugs, bottles and bowls of the demo and the tests.
ngdf_add_library(ngdf_geometry
  SOURCES control_points.cc depth_render.cc farthest_point_sampling.cc geometry.cc gripper.cc mesh.cc nearest_grasp.cc
          procedural_shapes.cc sdf_grid.cc
  PUBLIC_DEPS ngdf_core)
