ngdf_add_library(ngdf_stages
  SOURCES
    register.cc
    ingest/ingest.cc ingest/procedural_shapes.cc
    queries/queries.cc
    render/depth_render.cc render/render.cc
  PUBLIC_DEPS ngdf_pipeline ngdf_core)
