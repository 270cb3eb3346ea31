// Stage "occupancy": labelled points for the encoder's occupancy pretraining. Points are uniform
// in the object's bounding box grown by `padding` on every side (NDF samples a voxel grid over
// the shape), labelled inside where the generalised winding number (Jacobson et al. 2013) is at
// least 0.5: robust to the small holes and flipped faces of ShapeNet meshes, unlike ray parity.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "io/occupancy_file.h"
#include "pipeline/stage.h"

namespace ngdf {

struct OccupancyOptions {
  int64_t points = 10000;            // labelled points per object
  double padding = 0.1;              // bounding box growth, as a fraction of its size, on each side
  std::string sampling = "uniform";  // uniform | jittered_grid

  template <class V>
  void Visit(V& v) {
    v("points", points, "labelled points per object (jittered_grid: rounded up to a cube, r^3)");
    v("padding", padding, "grow the bounding box by this fraction of its size on every side");
    v("sampling", sampling,
      "uniform: independent uniform points in the box; jittered_grid: NDF's, one point per cell of an r^3 grid "
      "over the box (r = ceil(cbrt(points))), placed uniformly within its cell (half-voxel jitter), stored in a "
      "seeded random order so that any prefix is spread over the box");
  }
  std::string Check() const;
};

// The grid resolution r of `sampling: jittered_grid`: the least r with r^3 >= points.
int64_t JitteredGridResolution(int64_t points);

// Generalised winding number of `point` with respect to the mesh: ~1 inside, ~0 outside.
double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& point);

OccupancyRecord MakeOccupancy(const std::string& object_id, const TriangleMesh& mesh, const OccupancyOptions& options,
                              uint64_t seed, class ThreadPool* pool, const CancellationToken* cancel = nullptr);

class OccupancyStage : public StageWithOptions<OccupancyOptions> {
 public:
  OccupancyStage() : StageWithOptions({"occupancy", {"ingest"}, 1, "inside/outside points for encoder pretraining"}) {}
  std::vector<std::string> LateOptions() const override { return {"sampling"}; }  // 0.2.0
  bool parallel_items() const override { return false; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeOccupancyStage();

}  // namespace ngdf
