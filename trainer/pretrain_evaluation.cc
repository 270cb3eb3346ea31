// The pretraining's measures: the frame head's loss and directions, and the occupancy score of an
// encoder on a set of objects (IoU at logit 0 and at the best threshold, the latent's shape, the
// frame head's errors), as the pretraining log and `ngdf eval-encoder` report them.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "field/network_frame.h"
#include "trainer/pretrain.h"

namespace ngdf {

double FrameHeadLoss(const float* w, int64_t channels, const float* latent, const FrameHeadTargets& targets,
                     double scale, float* w_grad, float* latent_grad) {
  double loss = 0;
  for (int k = 0; k < 2; ++k) {
    if (!(k == 0 ? targets.has_z : targets.has_x)) continue;
    const float* wk = w + k * channels;
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (int64_t c = 0; c < channels; ++c)
      v += double(wk[c]) * Eigen::Vector3d(latent[3 * c], latent[3 * c + 1], latent[3 * c + 2]);
    const Eigen::Vector3d t = (k == 0 ? targets.z : targets.x).cast<double>();
    const double norm = v.norm();
    if (!(norm > 1e-12)) {
      loss += 1.0;
      continue;
    }
    loss += 1.0 - v.dot(t) / norm;
    if (!w_grad && !latent_grad) continue;
    // d(1 - v.t / |v|) / dv = -(t / |v| - (v.t) v / |v|^3)
    const Eigen::Vector3d g = -scale * (t / norm - v.dot(t) * v / (norm * norm * norm));
    for (int64_t c = 0; c < channels; ++c) {
      const Eigen::Vector3d z(latent[3 * c], latent[3 * c + 1], latent[3 * c + 2]);
      if (w_grad) w_grad[k * channels + c] += float(z.dot(g));
      if (latent_grad)
        for (int d = 0; d < 3; ++d) latent_grad[3 * c + d] += float(double(wk[c]) * g[d]);
    }
  }
  return loss;
}

std::pair<Eigen::Vector3f, Eigen::Vector3f> FrameHeadDirections(const float* w, int64_t channels, const float* latent) {
  Eigen::Vector3f z = Eigen::Vector3f::Zero(), x = Eigen::Vector3f::Zero();
  for (int64_t c = 0; c < channels; ++c) {
    const Eigen::Vector3f v(latent[3 * c], latent[3 * c + 1], latent[3 * c + 2]);
    z += w[c] * v;
    x += w[channels + c] * v;
  }
  return {z, x};
}

FrameHeadTargets FrameTargetsOf(const std::string& object_id, const CloudSample& cloud,
                                const std::vector<std::string>& turn_categories) {
  // The network frame has the world's axes, so the object's axes are world_from_object's columns
  // (the scale augmentation scales along them and the turned camera rig leaves them be).
  FrameHeadTargets targets;
  const Eigen::Matrix3d rotation = cloud.world_from_object.linear();
  targets.z = rotation.col(2).cast<float>();
  targets.has_z = true;
  const std::string category = object_id.substr(0, object_id.find('_'));
  targets.has_x = std::find(turn_categories.begin(), turn_categories.end(), category) != turn_categories.end();
  if (targets.has_x) targets.x = rotation.col(0).cast<float>();
  return targets;
}

namespace {

// Logit thresholds of the best-threshold IoU: -8, -7.75, ..., 8.
constexpr int kThresholds = 65;
double Threshold(int t) { return -8.0 + 0.25 * t; }

}  // namespace

OccupancyScore EvaluateOccupancy(const VnEncoderLayout& encoder, const OccupancyDecoderLayout& decoder,
                                 const float* params, const std::vector<PretrainObject>& objects,
                                 const std::vector<std::pair<int, int>>& work, int64_t max_points, ThreadTeam& team,
                                 std::vector<VnEncoderWorkspace<float>>& encoder_ws,
                                 std::vector<OccupancyDecoderWorkspace<float>>& decoder_ws, const float* frame_head,
                                 const std::vector<std::string>& turn_categories) {
  OccupancyScore score;
  if (work.empty()) return OccupancyScore{-1, -1, 0, -1, -1, -1, -1, -1, 0};
  std::vector<double> bce(work.size());
  std::vector<int64_t> counts(work.size());
  // Per cloud and threshold t: predicted inside (logit > t) and inside, predicted inside, inside.
  std::vector<std::array<int64_t, kThresholds>> both(work.size()), predicted(work.size());
  std::vector<int64_t> inside(work.size());
  std::vector<Eigen::Vector3d> fractions(work.size());
  std::vector<double> up(work.size()), z_error(work.size(), -1), x_error(work.size(), -1);
  const auto angle_deg = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    const double n = double(a.norm()) * double(b.norm());
    return n > 0 ? std::acos(std::clamp(double(a.dot(b)) / n, -1.0, 1.0)) * 180.0 / M_PI : 180.0;
  };
  team.Run([&](int member) {
    ParameterVector<float> points;
    std::vector<float> logits, latent(size_t(encoder.config().latent_dim()));
    std::vector<int8_t> labels;
    for (size_t w = size_t(member); w < work.size(); w += size_t(team.size())) {
      const PretrainObject& object = objects[size_t(work[w].first)];
      const CloudSample& cloud = object.clouds[size_t(work[w].second)];
      const int64_t count =
          max_points > 0 ? std::min<int64_t>(max_points, object.occupancy.count()) : object.occupancy.count();
      std::vector<int64_t> indices(static_cast<size_t>(count));
      std::iota(indices.begin(), indices.end(), int64_t{0});
      OccupancyPointsInNetworkFrame(object.occupancy, cloud, indices, points, labels);
      VnEncodeInference(encoder, params, cloud.points.data(), int64_t(cloud.points.size() / 3),
                        encoder_ws[size_t(member)], latent.data());
      logits.resize(indices.size());
      OccupancyForward(decoder, params + encoder.parameter_count(), latent.data(), points.data(),
                       int64_t(indices.size()), decoder_ws[size_t(member)], logits.data());
      bce[w] = BinaryCrossEntropyWithLogits<float>(logits.data(), labels.data(), int64_t(indices.size()), nullptr);
      both[w].fill(0);
      predicted[w].fill(0);
      for (size_t i = 0; i < indices.size(); ++i) {
        const bool actual = labels[i] != 0;
        inside[w] += actual;
        // Thresholds t with logit > Threshold(t): t < (logit + 8) / 0.25.
        const int above = std::clamp(int(std::ceil((double(logits[i]) + 8.0) / 0.25)), 0, kThresholds);
        for (int t = 0; t < above; ++t) {
          ++predicted[w][size_t(t)];
          both[w][size_t(t)] += actual;
        }
      }
      counts[w] = int64_t(indices.size());
      fractions[w] = LatentEigenvalueFractions(latent.data(), int64_t(latent.size()));
      Eigen::Matrix3d second_moment = Eigen::Matrix3d::Zero();
      for (size_t c = 0; 3 * c + 2 < latent.size(); ++c) {
        const Eigen::Vector3d z(latent[3 * c], latent[3 * c + 1], latent[3 * c + 2]);
        second_moment += z * z.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(second_moment);
      up[w] = std::abs(solver.eigenvectors().col(2).z());  // eigenvalues ascend: col 2 is the principal
      if (frame_head) {
        const int64_t channels = encoder.config().latent_channels;
        const auto [z, x] = FrameHeadDirections(frame_head, channels, latent.data());
        const FrameHeadTargets targets = FrameTargetsOf(object.id, cloud, turn_categories);
        z_error[w] = angle_deg(z, targets.z);
        if (targets.has_x && z.norm() > 0) {
          const Eigen::Vector3f unit_z = z.normalized();
          x_error[w] = angle_deg(x - x.dot(unit_z) * unit_z, targets.x);
        }
      }
    }
  });
  std::array<int64_t, kThresholds> total_both{}, total_predicted{};
  int64_t total_inside = 0;
  double weighted_bce = 0;
  for (size_t w = 0; w < work.size(); ++w) {
    for (int t = 0; t < kThresholds; ++t) {
      total_both[size_t(t)] += both[w][size_t(t)];
      total_predicted[size_t(t)] += predicted[w][size_t(t)];
    }
    total_inside += inside[w];
    weighted_bce += bce[w] * double(counts[w]);
    score.points += counts[w];
    score.second_fraction += fractions[w][1] / double(work.size());
    score.rank2_fraction += (fractions[w][1] >= 0.01 ? 1.0 : 0.0) / double(work.size());
    score.up_cos += up[w] / double(work.size());
  }
  score.clouds = int64_t(work.size());
  score.bce = weighted_bce / double(score.points);
  const auto median = [](std::vector<double> values) {
    values.erase(std::remove(values.begin(), values.end(), -1.0), values.end());
    if (values.empty()) return -1.0;
    std::sort(values.begin(), values.end());
    return values.size() % 2 ? values[values.size() / 2]
                             : 0.5 * (values[values.size() / 2 - 1] + values[values.size() / 2]);
  };
  if (frame_head) {
    score.frame_z_error_deg = median(z_error);
    score.frame_x_error_deg = median(x_error);
  }
  auto iou_at = [&](int t) {
    const int64_t u = total_predicted[size_t(t)] + total_inside - total_both[size_t(t)];
    return u > 0 ? double(total_both[size_t(t)]) / double(u) : 0.0;
  };
  score.iou = iou_at(32);  // Threshold(32) == 0
  for (int t = 0; t < kThresholds; ++t)
    if (iou_at(t) > score.best_iou) {
      score.best_iou = iou_at(t);
      score.best_threshold = Threshold(t);
    }
  return score;
}

}  // namespace ngdf
