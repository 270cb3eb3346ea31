# What the trainer hands to the planner: the exported-model schema (field/model_file.h, its one
# writer and reader), network tensor and configuration I/O, and the network-frame convention.
ngdf_add_library(ngdf_field
  SOURCES tensor_io.cc network_frame.cc model_file.cc
  PUBLIC_DEPS ngdf_models ngdf_io)
