// Stage "perceive" (and `ngdf perceive CAPTURE`): captured depth images or clouds in a folder,
// each segmented, sampled, placed in the robot's base frame and given a surface and its SDF
// (perception/capture.h). One item per capture, named by its file's stem without "_depth";
// outputs in perceive/<id>/ (docs/formats.md): object.pcd, cloud.h5, surface.obj, sdf.h5,
// perceive.json and, for depth images, perceive.png.
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "perception/capture.h"
#include "pipeline/stage.h"

namespace ngdf {

struct PerceiveStageOptions {
  PathOption root;                      // the folder of captures
  std::string pattern = "*_depth.npy";  // glob on the file names in root
  PerceiveOptions perceive;

  template <class V>
  void Visit(V& v) {
    v("root", root, "folder of captures: depth images with NAME_camera.json beside them, or camera-frame clouds");
    v("pattern", pattern, "glob on the file names in root (*_depth.npy, *.png, *.pcd, *.ply)");
    perceive.Visit(v);
  }
  std::string Check() const;
};

class PerceiveStage : public StageWithOptions<PerceiveStageOptions> {
 public:
  PerceiveStage()
      : StageWithOptions(
            {"perceive",
             {},
             1,
             "captured depth images or clouds: the object segmented (PCL), sampled, placed, its surface and SDF"}) {}
  std::vector<StageItem> ListItems(const StageContext& context) override;
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;

 private:
  std::filesystem::path CaptureFile(const StageItem& item) const;
};

std::unique_ptr<Stage> MakePerceiveStage();

}  // namespace ngdf
