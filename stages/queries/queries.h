// Stage "queries": N random gripper poses around each object, each labelled with its nearest
// positive grasp and the 6 control-point distances to it (NGDF paper IV-A, IV-C).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "io/object_file.h"
#include "io/queries_file.h"
#include "pipeline/stage.h"

namespace ngdf {

// Which grasps are an object's positives.
enum class PositivesSource {
  kSource,   // the ingested (FleX) labels
  kRelabel,  // the relabel stage's Bullet labels
  kFilter,   // the Bullet positives that pass the filter stage
};
template <>
struct EnumTable<PositivesSource> {
  static constexpr std::pair<PositivesSource, const char*> kNames[] = {{PositivesSource::kSource, "source"},
                                                                       {PositivesSource::kRelabel, "relabel"},
                                                                       {PositivesSource::kFilter, "filter"}};
};

struct QueriesOptions {
  int64_t count = 1000000;               // query poses per object
  double radius_m = 0.5;                 // positions uniform in this ball around the object origin
  bool symmetric = true;                 // a grasp and its half turn about z are the same grasp
  bool include_positives = true;         // append the positives as zero-distance rows
  double validation_fraction = 0.05;     // rows flagged for validation
  double near_fraction = 0.0;            // share of queries drawn near positives instead
  double near_position_sigma_m = 0.02;   // their Gaussian position spread
  double near_rotation_sigma_rad = 0.2;  // their Gaussian rotation spread (axis-angle)
  PositivesSource positives = PositivesSource::kSource;

  template <class V>
  void Visit(V& v) {
    v("count", count, "query poses per object");
    v("radius_m", radius_m, "positions uniform in a ball of this radius around the object origin (m)");
    v("symmetric", symmetric, "treat a grasp and its half turn about the approach axis as the same grasp");
    v("include_positives", include_positives, "append the positives themselves as zero-distance rows");
    v("validation_fraction", validation_fraction, "fraction of rows flagged as validation");
    v("near_fraction", near_fraction, "fraction of queries drawn near positives (Gaussian); 0 = off");
    v("near_position_sigma_m", near_position_sigma_m, "position sigma of near-positive queries (m)");
    v("near_rotation_sigma_rad", near_rotation_sigma_rad, "rotation sigma of near-positive queries (rad)");
    v("positives", positives,
      "which grasps are positives: source (ingested FleX labels), relabel (Bullet labels) or filter (Bullet labels "
      "that pass the contact filter)");
  }
  std::string Check() const;
};

// The positives of an object under the chosen source, with their indices in the object's grasps.
// `labels` are the per-grasp 0/1 labels of the chosen source (the object's FleX labels, or the
// relabel stage's Bullet labels).
std::vector<Eigen::Isometry3d> SelectPositives(const ObjectRecord& object, const std::vector<int8_t>& labels,
                                               std::vector<int32_t>* indices);

// Builds the labelled queries of one object (deterministic in seed; any thread count).
QueriesRecord MakeQueries(const ObjectRecord& object, const std::vector<int8_t>& labels, const QueriesOptions& options,
                          uint64_t seed, class ThreadPool* pool, const CancellationToken* cancel = nullptr);

class QueriesStage : public StageWithOptions<QueriesOptions> {
 public:
  QueriesStage() : StageWithOptions({"queries", {}, 1, "query poses with nearest-positive labels"}) {}
  std::vector<std::string> dependencies() const override {
    if (options_.positives == PositivesSource::kRelabel) return {"ingest", "relabel"};
    if (options_.positives == PositivesSource::kFilter) return {"ingest", "filter"};
    return {"ingest"};
  }
  bool parallel_items() const override { return false; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeQueriesStage();

}  // namespace ngdf
