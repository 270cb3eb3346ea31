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
#include "planner/sdf_grid.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

nlohmann::json Report(const Capture& capture, const PerceiveOptions& options, const Perception& p, const SdfGrid& sdf) {
  const SegmentSummary& s = p.segmentation.summary;
  return {{"source", fs::absolute(capture.source).string()},
          {"options", OptionsToJson(const_cast<PerceiveOptions&>(options))},
          {"segmentation",
           {{"input_points", s.input_points},
            {"cropped_points", s.cropped_points},
            {"plane_inliers", s.plane_inliers},
            {"voxel_points", s.voxel_points},
            {"above_plane", s.above_plane},
            {"outliers", s.outliers},
            {"cluster_sizes", s.cluster_sizes},
            {"kept_cluster", s.kept_cluster},
            {"object_points", s.object_points},
            {"plane", {s.plane[0], s.plane[1], s.plane[2], s.plane[3]}}}},
          {"surface",
           {{"vertices", p.surface_summary.vertices},
            {"faces", p.surface_summary.faces},
            {"unsupported_vertices", p.surface_summary.unsupported_vertices},
            {"sdf_cells", {sdf.cells.x(), sdf.cells.y(), sdf.cells.z()}},
            {"sdf_delta_m", sdf.delta}}}};
}

}  // namespace

std::string PerceiveStageOptions::Check() const {
  if (root.empty()) return "root: a folder of captures is needed";
  if (pattern.empty()) return "pattern must not be empty";
  return perceive.Check();
}

nlohmann::json PerceiveInto(const fs::path& dir, const Capture& capture, const PerceiveOptions& options,
                            bool timings_in_file, Perception* out) {
  Perception local;
  Perception& p = out ? *out : local;
  p = Perceive(capture, options);
  auto clock = Clock::now();
  const SdfGrid sdf = BuildSdf(p.surface);
  const double sdf_seconds = SecondsSince(clock);
  clock = Clock::now();
  WritePerception(dir, capture, p);
  CommitFileAtomic(dir / "sdf.h5", [&](const fs::path& t) { WriteSdfFile(t, sdf); });
  nlohmann::json report = Report(capture, options, p, sdf);
  const nlohmann::json seconds = {{"segment", p.seconds_segment},
                                  {"sample", p.seconds_sample},
                                  {"surface", p.seconds_surface},
                                  {"sdf", sdf_seconds},
                                  {"write", SecondsSince(clock)}};
  if (timings_in_file) report["seconds"] = seconds;
  CommitFileAtomic(dir / "perceive.json",
                   [&](const fs::path& t) { std::ofstream(t) << std::setw(2) << report << "\n"; });
  report["seconds"] = seconds;
  return report;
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
  const nlohmann::json report = PerceiveInto(context.stage_dir / item.id, capture, options, false);
  return {{"object_points", report["segmentation"]["object_points"]}, {"seconds", report["seconds"]}};
}

std::unique_ptr<Stage> MakePerceiveStage() { return std::make_unique<PerceiveStage>(); }

}  // namespace ngdf
