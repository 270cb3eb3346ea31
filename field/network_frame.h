// The network-frame convention that the trainer and the planner share (docs/frames.md): which
// frame a field's poses are given in, where the shape latent comes from, the axes of a cloud's
// network frame, and which of an object's rendered clouds training never saw.
//
// The cloud frame: origin at the mean of the 1500-point cloud; axes those of the world in which
// the cloud was seen (`world`, the original's planner), the object's (`object`, the original's
// training frame "pctr"), or read from the cloud's own equivariant latent (`latent`, LatentAxes;
// `latent_fit`, z from a linear readout fitted to the training clouds, FitAxisReadout), or
// fitted to the cloud's geometry as a surface of revolution (`revolution`, RevolutionAxes).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "io/clouds_file.h"

namespace ngdf {

// The frame a field's input poses are expressed in.
enum class PoseFrame {
  kObject,  // the object frame of ngdf.object: one fixed object pose, no cloud
  kCloud,   // the network frame of a cloud (origin at its mean, axes by CloudAxes)
};
template <>
struct EnumTable<PoseFrame> {
  static constexpr std::pair<PoseFrame, const char*> kNames[] = {{PoseFrame::kObject, "object"},
                                                                 {PoseFrame::kCloud, "cloud"}};
};

// Where the shape input comes from.
enum class LatentSource {
  kNone,    // no latent
  kZero,    // zeros of latent_dim (the encoder-free ablation)
  kCached,  // the embed stage's latent of the row's cloud (the frozen encoder, exported beside the decoder)
};
template <>
struct EnumTable<LatentSource> {
  static constexpr std::pair<LatentSource, const char*> kNames[] = {
      {LatentSource::kNone, "none"}, {LatentSource::kZero, "zero"}, {LatentSource::kCached, "cached"}};
};

// The axes of a cloud's network frame.
enum class CloudAxes { kWorld, kObject, kLatent, kLatentFit, kRevolution, kFrameHead };
template <>
struct EnumTable<CloudAxes> {
  static constexpr std::pair<CloudAxes, const char*> kNames[] = {
      {CloudAxes::kWorld, "world"},           {CloudAxes::kObject, "object"},
      {CloudAxes::kLatent, "latent"},         {CloudAxes::kLatentFit, "latent_fit"},
      {CloudAxes::kRevolution, "revolution"}, {CloudAxes::kFrameHead, "frame_head"}};
};

// cloud_axes values whose network frame is read from each cloud's latent: latent, latent_fit and
// frame_head.
inline bool AxesFromLatent(CloudAxes cloud_axes) {
  return cloud_axes == CloudAxes::kLatent || cloud_axes == CloudAxes::kLatentFit || cloud_axes == CloudAxes::kFrameHead;
}
// The number of readout weights a cloud_axes value keeps beside the model (axis_readout): C for
// latent_fit (z), 2 C for frame_head (z, then x), none otherwise; C = latent_dim / 3.
inline int64_t AxisReadoutSize(CloudAxes cloud_axes, int64_t latent_dim) {
  return cloud_axes == CloudAxes::kLatentFit   ? latent_dim / 3
         : cloud_axes == CloudAxes::kFrameHead ? 2 * (latent_dim / 3)
                                               : 0;
}
// cloud_axes values whose network frame each observed cloud fixes on its own (from its latent or
// its points): they turn with the cloud, so rotation augmentation cancels, and they are computed
// once per cloud.
inline bool AxesFromCloud(CloudAxes cloud_axes) {
  return AxesFromLatent(cloud_axes) || cloud_axes == CloudAxes::kRevolution;
}

// The split of one object's rendered clouds: the last `held_out_clouds` fraction never reaches a
// training row; validation and the level-set evaluation draw from them.
struct CloudSplit {
  double held_out_clouds = 0.2;
  // Clouds [0, TrainingClouds(n)) feed training rows, the rest are held out (none held out when
  // that would leave no training cloud).
  int64_t TrainingClouds(int64_t clouds) const;
  // The first cloud validation and evaluation draw from: the first held-out one, or 0 (every
  // cloud) when none is held out.
  int64_t FirstEvaluationCloud(int64_t clouds) const;
};

// The network frame of a rendered cloud, as a transform from the object frame. `latent` is the
// cloud's latent in world axes (latent_dim values), read only by cloud_axes latent and
// latent_fit; `axis_readout` (latent_dim / 3 weights) only by latent_fit.
Eigen::Isometry3d NetworkFromObject(const CloudSample& cloud, CloudAxes cloud_axes, const float* latent = nullptr,
                                    int64_t latent_dim = 0, const std::vector<double>* axis_readout = nullptr);
// The same for network axes given as a rotation from the world's axes.
Eigen::Isometry3d NetworkFromObject(const CloudSample& cloud, const Eigen::Matrix3d& network_from_world_axes);
// The rotation from the cloud's stored points (world axes) to the network frame's axes.
Eigen::Matrix3d NetworkFromCloudAxes(const CloudSample& cloud, CloudAxes cloud_axes, const float* latent = nullptr,
                                     int64_t latent_dim = 0, const std::vector<double>* axis_readout = nullptr);

// cloud_axes: latent. The axes (columns, in the axes of `latent` and `points`) that a cloud's
// equivariant latent defines: z is the principal direction of its 3-vectors, signed toward their
// sum; x is the principal direction of the centred points across z, signed by their third moment.
// Rotating cloud and latent by R rotates the axes by R, so the network input no longer depends on
// the cloud's orientation and rotation augmentation cancels. A zero latent gives the identity.
// With `axis_readout`, z is the readout's combination of the 3-vectors instead (ReadAxis).
Eigen::Matrix3d LatentAxes(const float* latent, int64_t latent_dim, const PointsF& points,
                           const std::vector<double>* axis_readout = nullptr);

// cloud_axes: frame_head. The axes (columns, in the latent's axes) that the encoder's frame head
// (trainer/pretrain.h) reads from a latent: z from the readout's first latent_dim / 3 weights, x
// from the other half made orthogonal to z (any direction across z where it reads none). Rotating
// the latent rotates the axes. A latent from which the head reads no z gives the identity.
Eigen::Matrix3d FrameHeadAxes(const float* latent, int64_t latent_dim, const std::vector<double>& readout);

// cloud_axes: revolution. Axes (columns, in the axes of `points`, which are centred on their
// mean) fitted to the cloud as a surface of revolution, for open containers such as mugs, cups
// and bowls. The normal lines of a surface of revolution all meet its axis; the axis is the line
// that the points' normal lines (12-neighbour PCA normals) meet best, by reweighted least
// squares on the line-complex residual a . ((p - c) x n) (so a handle counts little). z is that
// axis, pointing away from the closed end (the points near the axis, a bottom); x points toward
// the cloud's farthest part from the axis (a handle), else along its spread across z. Rotating
// the points rotates the axes. Fewer than 24 points give the identity.
Eigen::Matrix3d RevolutionAxes(const PointsF& points);

// The eigenvalues (descending) of a latent's second moment sum_c z_c z_c^T over its 3-vectors,
// as fractions of their sum: how many directions the latent spans. (1, 0, 0) is rank one: the
// latent names one direction and nothing about the turn about it. A zero latent gives zeros.
// Rotating the latent leaves them unchanged.
Eigen::Vector3d LatentEigenvalueFractions(const float* latent, int64_t latent_dim);
// The number of fractions of at least `floor` (the latent's rank for that floor).
int LatentRank(const Eigen::Vector3d& fractions, double floor = 0.01);

// cloud_axes: latent_fit. A linear map from a latent to a direction, sum_c w_c z_c over its
// 3-vectors z_c: rotating the latent rotates the direction, so it is as equivariant as the
// encoder. FitAxisReadout chooses the weights w (latent_dim / 3) by ridge least squares so that,
// over the given clouds, the direction read from each latent (scaled to unit norm) is the
// object's z axis in that cloud's world axes: the clouds' poses are known while training, and
// the readout needs only the latent at planning time. Why: the principal direction of a
// partially trained latent is often not the object's axis (a bottle's swaps between two).
std::vector<double> FitAxisReadout(const std::vector<const float*>& latents,
                                   const std::vector<Eigen::Vector3d>& object_z_in_world, int64_t latent_dim,
                                   double ridge);
// The readout's unit direction for one latent (zero when the combination vanishes).
Eigen::Vector3d ReadAxis(const float* latent, int64_t latent_dim, const std::vector<double>& axis_readout);

}  // namespace ngdf
