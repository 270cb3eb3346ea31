#include "stages/render/render.h"

#include <cmath>

#include "core/atomic_file.h"
#include "core/thread_pool.h"

namespace ngdf {

nlohmann::json RenderStage::RunItem(const StageContext& context, const StageItem& item) {
  CloudsRecord record;
  record.object_id = item.id;
  // Relative to the clouds file, so the bytes do not depend on where the workdir is.
  record.object_file = "../ingest/" + item.id + ".h5";
  const ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  record.cameras = options_.Cameras();
  record.samples.resize(static_cast<size_t>(options_.clouds_per_object));
  // Samples are independent and seeded by index: parallel inside the object, same bytes.
  context.pool->ParallelFor(
      options_.clouds_per_object,
      [&](int64_t s, int) {
        record.samples[size_t(s)] =
            RenderCloudSample(object, options_, record.cameras, SampleSeed(context.seed, item.id, int(s)));
      },
      context.cancel);
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const std::filesystem::path& temporary) { WriteCloudsFile(temporary, record); });
  int redraws = 0;
  double merged = 0;
  for (const auto& s : record.samples) {
    redraws += s.attempts - 1;
    merged += s.merged_points;
  }
  nlohmann::json summary = {{"clouds", record.samples.size()},
                            {"redraws", redraws},
                            {"mean_merged_points", std::lround(merged / double(record.samples.size()))}};
  const VisibilityCue cue = MeasureVisibilityCue(record);
  summary["cue_mean_offset_up_mm"] = std::round(cue.mean_up_m * 1e4) / 10;
  summary["cue_fraction_up"] = std::round(cue.fraction_up * 1e3) / 1e3;
  return summary;
}

std::unique_ptr<Stage> MakeRenderStage() { return std::make_unique<RenderStage>(); }

}  // namespace ngdf
