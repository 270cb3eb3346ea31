#include "trainer/encoder_eval.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/hash.h"
#include "core/random.h"
#include "geometry/geometry.h"

namespace ngdf {
namespace {

std::string CategoryOfId(const std::string& id) { return id.substr(0, id.find('_')); }

// The largest relative equivariance error over the object's clouds: each cloud turned by its own
// seeded rotation R, encoded, against R applied to each 3-vector of the cloud's latent.
double EquivarianceError(const VnEncoderLayout& layout, const float* params, const PretrainObject& object,
                         uint64_t seed, ThreadTeam& team, std::vector<VnEncoderWorkspace<float>>& workspaces) {
  std::vector<double> errors(object.clouds.size(), 0.0);
  team.Run([&](int member) {
    std::vector<float> latent(size_t(layout.config().latent_dim())), turned_latent(latent.size());
    for (size_t c = size_t(member); c < object.clouds.size(); c += size_t(team.size())) {
      const CloudSample& cloud = object.clouds[c];
      const int64_t n = int64_t(cloud.points.size() / 3);
      Random random(MixSeed(seed, HashBytes(object.id)), uint64_t(c));
      const Eigen::Matrix3f rotation = UniformRotation(random).cast<float>();
      std::vector<float> turned(cloud.points.size());
      for (int64_t i = 0; i < n; ++i) {
        const Eigen::Vector3f p(cloud.points.data()[3 * i], cloud.points.data()[3 * i + 1],
                                cloud.points.data()[3 * i + 2]);
        const Eigen::Vector3f q = rotation * p;
        for (int k = 0; k < 3; ++k) turned[size_t(3 * i + k)] = q[k];
      }
      VnEncodeInference(layout, params, cloud.points.data(), n, workspaces[size_t(member)], latent.data());
      VnEncodeInference(layout, params, turned.data(), n, workspaces[size_t(member)], turned_latent.data());
      double difference = 0, norm = 0;
      for (size_t k = 0; 3 * k + 2 < latent.size(); ++k) {
        const Eigen::Vector3f z(latent[3 * k], latent[3 * k + 1], latent[3 * k + 2]);
        const Eigen::Vector3f z_turned(turned_latent[3 * k], turned_latent[3 * k + 1], turned_latent[3 * k + 2]);
        difference += (z_turned - rotation * z).cast<double>().squaredNorm();
        norm += z.cast<double>().squaredNorm();
      }
      errors[c] = norm > 0 ? std::sqrt(difference / norm) : 0.0;
    }
  });
  return errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end());
}

std::vector<std::pair<int, int>> AllClouds(const std::vector<PretrainObject>& objects,
                                           const std::vector<size_t>& which) {
  std::vector<std::pair<int, int>> work;
  for (size_t o : which)
    for (size_t c = 0; c < objects[o].clouds.size(); ++c) work.emplace_back(int(o), int(c));
  return work;
}

std::string Fixed(double value, int digits) {
  std::ostringstream text;
  text.setf(std::ios::fixed);
  text.precision(digits);
  text << value;
  return text.str();
}

}  // namespace

EncoderEvaluation EvaluateEncoder(const EncoderFile& file, const std::vector<PretrainObject>& objects,
                                  int64_t max_points, uint64_t seed, int threads) {
  NGDF_CHECK_INPUT(!objects.empty(), "eval-encoder: no objects to evaluate");
  const VnEncoderLayout encoder(file.encoder);
  const OccupancyDecoderLayout decoder(file.decoder);
  const int64_t frame_offset = encoder.parameter_count() + decoder.parameter_count();
  const float* frame_head = file.frame_head ? file.state.params.data() + frame_offset : nullptr;
  NGDF_CHECK_INPUT(
      int64_t(file.state.params.size()) == frame_offset + (file.frame_head ? FrameHeadParameterCount(file.encoder) : 0),
      "eval-encoder: the encoder file holds " << file.state.params.size() << " parameters, its "
                                              << "configuration needs " << frame_offset);
  ThreadTeam team(threads);
  std::vector<VnEncoderWorkspace<float>> encoder_ws(size_t(team.size()));
  std::vector<OccupancyDecoderWorkspace<float>> decoder_ws(size_t(team.size()));
  const std::set<std::string> train(file.train_objects.begin(), file.train_objects.end());
  const std::set<std::string> held_out(file.held_out_objects.begin(), file.held_out_objects.end());
  EncoderEvaluation evaluation;
  std::map<std::string, std::vector<size_t>> by_category;
  for (size_t o = 0; o < objects.size(); ++o) {
    NGDF_CHECK_INPUT(!objects[o].clouds.empty(), "eval-encoder: " << objects[o].id << " has no clouds");
    EncoderEvaluationRow row;
    row.name = objects[o].id;
    row.category = CategoryOfId(row.name);
    row.split = train.count(row.name) ? "train" : held_out.count(row.name) ? "held_out" : "unseen";
    row.score = EvaluateOccupancy(encoder, decoder, file.state.params.data(), objects, AllClouds(objects, {o}),
                                  max_points, team, encoder_ws, decoder_ws, frame_head, file.frame_turn_categories);
    row.equivariance_error = EquivarianceError(encoder, file.state.params.data(), objects[o], seed, team, encoder_ws);
    row.objects = 1;
    by_category[row.category].push_back(o);
    evaluation.objects.push_back(row);
  }
  for (const auto& [category, members] : by_category) {
    EncoderEvaluationRow row;
    row.name = row.category = category;
    row.score = EvaluateOccupancy(encoder, decoder, file.state.params.data(), objects, AllClouds(objects, members),
                                  max_points, team, encoder_ws, decoder_ws, frame_head, file.frame_turn_categories);
    for (size_t o : members)
      row.equivariance_error = std::max(row.equivariance_error, evaluation.objects[o].equivariance_error);
    row.objects = int64_t(members.size());
    evaluation.categories.push_back(row);
  }
  return evaluation;
}

std::string EncoderEvaluation::Table() const {
  std::ostringstream out;
  out << "| category | objects | clouds | IoU at logit 0 | best IoU (logit) | BCE | second eigenvalue fraction | "
         "clouds rank >= 2 | principal direction: mean abs cos with world z | equivariance error (max) | "
         "frame head: z error, median (deg) | frame head: x error, median (deg) |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto angle = [](double degrees) { return degrees < 0 ? std::string("-") : Fixed(degrees, 1); };
  for (const auto& row : categories)
    out << "| " << row.name << " | " << row.objects << " | " << row.score.clouds << " | " << Fixed(row.score.iou, 3)
        << " | " << Fixed(row.score.best_iou, 3) << " (" << Fixed(row.score.best_threshold, 2) << ") | "
        << Fixed(row.score.bce, 3) << " | " << Fixed(row.score.second_fraction, 4) << " | "
        << Fixed(row.score.rank2_fraction, 3) << " | " << Fixed(row.score.up_cos, 3) << " | " << row.equivariance_error
        << " | " << angle(row.score.frame_z_error_deg) << " | " << angle(row.score.frame_x_error_deg) << " |\n";
  return out.str();
}

std::string EncoderEvaluation::ObjectsCsv() const {
  std::ostringstream out;
  out << "object,category,split,clouds,iou,best_iou,best_threshold,bce,second_fraction,rank2_fraction,up_cos,"
         "equivariance_error,frame_z_error_deg,frame_x_error_deg\n";
  for (const auto& row : objects)
    out << row.name << ',' << row.category << ',' << row.split << ',' << row.score.clouds << ',' << row.score.iou << ','
        << row.score.best_iou << ',' << row.score.best_threshold << ',' << row.score.bce << ','
        << row.score.second_fraction << ',' << row.score.rank2_fraction << ',' << row.score.up_cos << ','
        << row.equivariance_error << ',' << row.score.frame_z_error_deg << ',' << row.score.frame_x_error_deg << '\n';
  return out.str();
}

}  // namespace ngdf
