// Stage "sample_grasps": antipodal grasp candidates for objects that come without grasps
// (bare meshes, procedural objects); objects with grasps pass theirs through unchanged.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/thread_pool.h"
#include "io/grasps_file.h"
#include "io/labels_file.h"
#include "io/object_file.h"
#include "pipeline/stage.h"

namespace ngdf {

// Whose grasps a shake test relabels: the ingested ones, or the sample_grasps stage's candidates.
enum class GraspSet { kIngest, kSampleGrasps };
template <>
struct EnumTable<GraspSet> {
  static constexpr std::pair<GraspSet, const char*> kNames[] = {{GraspSet::kIngest, "ingest"},
                                                                {GraspSet::kSampleGrasps, "sample_grasps"}};
};

struct SampleGraspsOptions {
  int candidates = 2000;            // per object (ACRONYM has 2000)
  double standoff_jitter_m = 0.01;  // uniform +- shift of the hand along its approach axis
  double clearance_m = 0.004;       // the contacts must be this much narrower than the opening
  int max_attempts_per_candidate = 50;

  template <class V>
  void Visit(V& v) {
    v("candidates", candidates, "grasp candidates per object");
    v("standoff_jitter_m", standoff_jitter_m, "uniform +- shift of the hand along its approach axis (m)");
    v("clearance_m", clearance_m, "the object must be this much narrower than the opening at the contacts (m)");
    v("max_attempts_per_candidate", max_attempts_per_candidate, "surface samples tried per wanted candidate");
  }
  std::string Check() const;
};

struct SamplingSummary {
  int64_t attempts = 0, no_opposite = 0, too_wide = 0, hand_collides = 0;
};

// Deterministic in seed. Never returns a candidate whose open hand touches the mesh. Throws
// Cancelled when `cancel` is set (checked every 4096 attempts).
GraspsRecord SampleAntipodalGrasps(const ObjectRecord& object, const SampleGraspsOptions& options, uint64_t seed,
                                   SamplingSummary* summary = nullptr, const CancellationToken* cancel = nullptr);

class SampleGraspsStage : public StageWithOptions<SampleGraspsOptions> {
 public:
  SampleGraspsStage()
      : StageWithOptions({"sample_grasps", {"ingest"}, 1, "antipodal grasp candidates for meshes without grasps"}) {}
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeSampleGraspsStage();

// The grasps a later stage works on: the ingested ones, or those of sample_grasps. Replaces
// object.object_from_grasp (and drops the FleX labels, which belong to the ingested set).
void UseGraspSource(const StageContext& context, GraspSet source, ObjectRecord& object);
// The same for a labels file's grasp_source attribute (its name; a bad one names the file).
void UseGraspSource(const StageContext& context, const LabelsRecord& labels, ObjectRecord& object);

}  // namespace ngdf
