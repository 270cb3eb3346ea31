// Stage "render": K partial point clouds per object (rendering/cloud_render.h), one clouds file
// per object.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pipeline/stage.h"
#include "rendering/cloud_render.h"

namespace ngdf {

class RenderStage : public StageWithOptions<RenderOptions> {
 public:
  RenderStage() : StageWithOptions({"render", {"ingest"}, 1, "4-view partial clouds, farthest point sampled"}) {}
  // 0.2.0; views_per_cloud after 0.3.0, 2026-12-25.
  std::vector<std::string> LateOptions() const override {
    return {"camera_rig",        "object_scale_range",        "depth_noise_per_m2", "grazing_dropout",
            "grazing_start_deg", "depth_quantization_per_m2", "views_per_cloud"};
  }
  // Samples of one object run in parallel on the pool; objects one after the other.
  bool parallel_items() const override { return false; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeRenderStage();

}  // namespace ngdf
