#include "stages/register.h"

#include "pipeline/stage.h"
#include "stages/ingest/ingest.h"

namespace ngdf {

void RegisterBuiltinStages(StageRegistry& registry) {
  registry.Register(&MakeIngestStage);
}

}  // namespace ngdf
