# Files: the HDF5 helpers, every stage file's schema, mesh import and export (assimp, in a child
# process) and point-cloud readers and writers.
ngdf_add_library(ngdf_io
  SOURCES acronym_file.cc clouds_file.cc grasps_file.cc hdf5_attributes.cc hdf5_file.cc hdf5_probe.cc labels_file.cc latents_file.cc mesh_io.cc
          object_file.cc occupancy_file.cc point_cloud_io.cc point_cloud_read.cc queries_file.cc schema.cc sdf_file.cc
  PUBLIC_DEPS ngdf_geometry
  PRIVATE_DEPS assimp::assimp ngdf_hdf5)
