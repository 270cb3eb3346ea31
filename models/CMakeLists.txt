# Network code on Eigen only: layers with forward/backward, flat parameter buffers, the thread team.
ngdf_add_library(ngdf_models
  SOURCES
    thread_team.cc
    mlp.cc
    bf16_products.cc
    vn_layers.cc
    vn_encoder.cc
    occupancy_decoder.cc
  PUBLIC_DEPS ngdf_core)
