// Registers every built-in stage, in pipeline order.
#pragma once

namespace ngdf {
class StageRegistry;
void RegisterBuiltinStages(StageRegistry& registry);
}  // namespace ngdf
