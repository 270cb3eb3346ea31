#include "stages/perceive/perceive.h"

#include <chrono>
#include <fstream>
#include <iomanip>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/strings.h"
#include "geometry/sdf_grid.h"
#include "io/sdf_file.h"

namespace ngdf {
namespace fs = std::filesystem;

std::string PerceiveStageOptions::Check() const {
  if (root.empty()) return "root: a folder of captures is needed";
  if (pattern.empty()) return "pattern must not be empty";
  return perceive.Check();
}

std::vector<StageItem> PerceiveStage::ListItems(const StageContext&) {
  const fs::path root = options_.root.path;
  NGDF_CHECK_INPUT(fs::is_directory(root), "stages.perceive.root: " << root.string() << " is not a folder");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(root))
    if (entry.is_regular_file() && GlobMatch(options_.pattern, entry.path().filename().string()))
      files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  NGDF_CHECK_INPUT(!files.empty(),
                   "stages.perceive: no file in " << root.string() << " matches '" << options_.pattern << "'");
  std::vector<StageItem> items;
  for (const fs::path& file : files) {
    StageItem item;
    item.id = CaptureName(file);
    Hasher hasher;
    hasher.Add(file.filename().string()).Add(HashFile(file));
    const fs::path camera = CameraFileBeside(file);
    if (!camera.empty() && fs::exists(camera)) hasher.Add(HashFile(camera));
    item.input_hash = hasher.Digest();
    items.push_back(item);
  }
  return items;
}

fs::path PerceiveStage::CaptureFile(const StageItem& item) const {
  for (const auto& entry : fs::directory_iterator(fs::path(options_.root.path)))
    if (GlobMatch(options_.pattern, entry.path().filename().string()) && CaptureName(entry.path()) == item.id)
      return entry.path();
  throw InputError("stages.perceive: the capture of " + item.id + " is gone from " + options_.root.path);
}

std::vector<fs::path> PerceiveStage::ItemOutputs(const StageContext& context, const StageItem& item) const {
  const fs::path dir = context.stage_dir / item.id;
  return {dir / "object.pcd", dir / "cloud.h5", dir / "surface.obj", dir / "sdf.h5", dir / "perceive.json"};
}

nlohmann::json PerceiveStage::RunItem(const StageContext& context, const StageItem& item) {
  const fs::path file = CaptureFile(item);
  const Capture capture = LoadCapture(file, CameraFileBeside(file));
  PerceiveOptions options = options_.perceive;
  options.seed = int64_t(MixSeed(context.seed, uint64_t(options_.perceive.seed)) >> 1);
  const nlohmann::json report =
      PerceiveInto(context.stage_dir / item.id, capture, options, OptionsToJson(options), false);
  return {{"object_points", report["segmentation"]["object_points"]}, {"seconds", report["seconds"]}};
}

std::unique_ptr<Stage> MakePerceiveStage() { return std::make_unique<PerceiveStage>(); }

}  // namespace ngdf
