// Stage "filter": the positives of the relabel stage that physics/grasp_filter.h keeps (opposing
// contact normals; optionally robustness to small offsets), one labels file per object.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "physics/grasp_filter.h"
#include "pipeline/stage.h"

namespace ngdf {

class FilterStage : public StageWithOptions<FilterOptions> {
 public:
  FilterStage() : StageWithOptions({"filter", {"relabel"}, 1, "positives with opposing contact normals"}) {}
  // The robustness test shake-tests in parallel inside an object.
  bool parallel_items() const override { return options_.robust_offsets == 0; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeFilterStage();

}  // namespace ngdf
