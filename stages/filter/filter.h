// Stage "filter": keeps the Bullet positives whose two finger contacts have opposing surface
// normals (cosine <= -0.98), which raised NGDF's level-set success (paper, Table I).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/grasps_file.h"
#include "pipeline/stage.h"

namespace ngdf {

class MeshQueries;

struct FilterOptions {
  double max_cosine = -0.98;  // keep when cos(normal_+x, normal_-x) <= this
  int pad_rays = 3;           // rays per pad: a pad_rays x pad_rays grid over the pad face
  double pad_half_y_m = 0.007;  // grid extent across the finger
  double pad_half_z_m = 0.02;   // grid extent along the finger

  template <class V> void Visit(V& v) {
    v("max_cosine", max_cosine, "keep a positive when the cosine between its contact normals is at most this");
    v("pad_rays", pad_rays, "rays per pad side: an N x N grid over the pad face (1 = the pad centre only)");
    v("pad_half_y_m", pad_half_y_m, "half extent of the ray grid across the finger (m)");
    v("pad_half_z_m", pad_half_z_m, "half extent of the ray grid along the finger (m)");
  }
  std::string Check() const;
};

struct ContactCheck {
  bool contact = false;              // both pads reach the surface
  Eigen::Vector3d points[2], normals[2];  // +x pad, -x pad
  double cosine = 1.0;
};

// From the open pose, rays from each pad along the closing axis; the first hit of each side
// (the point the closing pad meets first) gives that side's contact and normal.
ContactCheck CheckContacts(const MeshQueries& mesh, const Eigen::Isometry3d& object_from_grasp, const FilterOptions& options);

class FilterStage : public StageWithOptions<FilterOptions> {
 public:
  std::string name() const override { return "filter"; }
  std::vector<std::string> dependencies() const override { return {"relabel"}; }
  int schema_version() const override { return 1; }
  std::string description() const override { return "positives with opposing contact normals"; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeFilterStage();

}  // namespace ngdf
