ngdf_add_library(ngdf_stages
  SOURCES
    register.cc
    checkpoint_folder.cc
    ingest/ingest.cc
    queries/queries.cc
    relabel/relabel.cc
    sample_grasps/sample_grasps.cc
    filter/filter.cc
    render/render.cc
    occupancy/occupancy.cc
    pretrain/pretrain.cc
    embed/embed.cc
    train/train.cc
    export/export.cc
    levelset/levelset.cc
    plan/plan.cc plan/plan_results.cc
    perceive/perceive.cc
  PUBLIC_DEPS ngdf_physics ngdf_trainer ngdf_planner ngdf_perception ngdf_rendering ngdf_pipeline ngdf_io ngdf_distributed
  PRIVATE_DEPS ngdf_plot)
