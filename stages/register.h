// Registers every built-in stage, in pipeline order.
#pragma once

namespace ngdf {
class StageRegistry;
void RegisterBuiltinStages(StageRegistry& registry);
// A registry of every built-in stage, made once (the command table's and the tests').
const StageRegistry& BuiltinStages();
}  // namespace ngdf
