#include "stages/register.h"

#include "pipeline/stage.h"
#include "stages/embed/embed.h"
#include "stages/export/export.h"
#include "stages/filter/filter.h"
#include "stages/ingest/ingest.h"
#include "stages/levelset/levelset.h"
#include "stages/occupancy/occupancy.h"
#include "stages/perceive/perceive.h"
#include "stages/plan/plan.h"
#include "stages/pretrain/pretrain.h"
#include "stages/queries/queries.h"
#include "stages/relabel/relabel.h"
#include "stages/render/render.h"
#include "stages/sample_grasps/sample_grasps.h"
#include "stages/train/train.h"

namespace ngdf {

void RegisterBuiltinStages(StageRegistry& registry) {
  registry.Register(&MakeIngestStage);
  registry.Register(&MakeSampleGraspsStage);
  registry.Register(&MakeRelabelStage);
  registry.Register(&MakeFilterStage);
  registry.Register(&MakeRenderStage);
  registry.Register(&MakeQueriesStage);
  registry.Register(&MakeOccupancyStage);
  registry.Register(&MakePretrainStage);
  registry.Register(&MakeEmbedStage);
  registry.Register(&MakeTrainStage);
  registry.Register(&MakeExportStage);
  registry.Register(&MakeLevelSetStage);
  registry.Register(&MakePlanStage);
  registry.Register(&MakePerceiveStage);
}

const StageRegistry& BuiltinStages() {
  static const StageRegistry registry = [] {
    StageRegistry r;
    RegisterBuiltinStages(r);
    return r;
  }();
  return registry;
}

}  // namespace ngdf
