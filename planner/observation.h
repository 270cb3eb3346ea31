// What a field sees of one observed cloud: the network frame the cloud fixes, the latent that
// the field's own encoder makes of it (a new observation, never a cached training latent), and
// the cloud's points in that frame (for clearance terms and contact counts).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "io/clouds_file.h"
#include "planner/grasp_field.h"

namespace ngdf {

struct CloudObservation {
  // The network frame from the object frame (identity for a field in the object frame). For a
  // rendered cloud the object frame is known, so results can be compared with the labels; the
  // field itself reads only network_from_world's rotation, which the cloud alone fixes.
  Eigen::Isometry3d network_from_object = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d network_from_world = Eigen::Isometry3d::Identity();
  std::vector<float> latent;            // latent_dim values (zeros for latent: zero)
  std::vector<Eigen::Vector3d> points;  // the cloud in the network frame (empty in the object frame)
};

// `cloud` may be null only for a field in the object frame. Cloud-axes fields read their axes
// from the cloud (world axes) or from its latent (latent, latent_fit); object axes use the
// cloud's stored object pose (the original's training frame, an oracle of pose at planning time).
CloudObservation ObserveCloud(const GraspField& field, const CloudSample* cloud);

}  // namespace ngdf
