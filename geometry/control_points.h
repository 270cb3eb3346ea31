// NGDF's 6 control points and the per-point L1 pose distance (paper Eq. 3).
//
// NGDF maps its points through poses in the PyBullet hand convention, T_bullet = T_acronym Rz(-90);
// expressed in the ACRONYM hand frame (p_acronym = Rz(-90) p_bullet) they lie along +-y, 90 degrees
// from the finger axis. We keep exactly those points so our labels equal the original's metric.
#pragma once

#include <Eigen/Geometry>

namespace ngdf {

using ControlPoints = Eigen::Matrix<double, 6, 3>;  // one point per row, ACRONYM hand frame
using ControlDistances = Eigen::Matrix<double, 6, 1>;

const ControlPoints& HandControlPoints();

// Per-point L1 distances sum_xyz |a_from_q c_k - a_from_g c_k| for k = 0..5 (wrist poses).
ControlDistances ControlPointDistances(const Eigen::Isometry3d& a_from_query, const Eigen::Isometry3d& a_from_grasp);

// As above, but also against a_from_grasp * Rz(pi) (the hand's half-turn symmetry) and returns
// the one of the two with the smaller mean. `flipped` tells which won.
ControlDistances SymmetricControlPointDistances(const Eigen::Isometry3d& a_from_query,
                                                const Eigen::Isometry3d& a_from_grasp, bool* flipped = nullptr);

// The control points of a pose, as rows (for vectorised nearest-neighbour search).
ControlPoints TransformControlPoints(const Eigen::Isometry3d& a_from_hand);

}  // namespace ngdf
