// A small exported field with an encoder, and the planner's values on it, for the tests of the
// installed package (tests/consumer) and of the Python module (tests/python):
//   field_probe write MODEL.h5   writes a cloud-frame field (latent: cached, a 2-block VN encoder)
//   field_probe write-revolution MODEL.h5   the same field in the cloud's revolution axes
//   field_probe eval MODEL.h5    prints the probe cloud's latent and the values of ProbePoses
//   field_probe plan MODEL.h5    plans a reach-and-grasp (planner/grasp_planner.h, ngdf, 40
//                                iterations) for the probe cloud at (0.5, 0, 0.5) in the robot's
//                                base frame beside the probe box (ProbeBox), and prints
//                                {"status", "trajectory" (30 x 9 row-major), "cloud" (the points
//                                in the base frame, 64 x 3), "field_distance",
//                                "min_clearance", "final_grasp" (16 row-major)}
//   field_probe frames MODEL.h5  the network frame the planner reads from the probe cloud at
//                                (0.5, 0, 0.5) (ObserveForPlanning: {"cloud" (64 x 3),
//                                "network_from_base" (16 row-major), "latent"}) and its
//                                "revolution_axes" (9 row-major)
//   field_probe write-encoder[-frame] E.h5 / eval-encoder E.h5: a shape encoder at its initialisation
//                                (with a frame head: -frame), and
//                                the probe cloud's latent and the logits of its first 16 points
// as one JSON object: {"latent": [...], "poses": [[16 row-major]...], "distances": [...],
// "gradients": [[6]...]}. The probe cloud and poses are the formulas below, which
// tests/consumer/consumer.cc repeats.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "field/model_file.h"
#include "field/network_frame.h"
#include "geometry/gripper.h"
#include "geometry/sdf_grid.h"
#include "planner/grasp_field.h"
#include "planner/grasp_planner.h"
#include "trainer/pretrain_checkpoint.h"

namespace {

using namespace ngdf;

std::vector<float> ProbeCloud() {
  std::vector<float> points;
  for (int i = 0; i < 64; ++i) {
    points.push_back(0.05f * std::cos(float(i)));
    points.push_back(0.05f * std::sin(1.3f * float(i)));
    points.push_back(0.08f * std::cos(0.7f * float(i)));
  }
  return points;
}

std::vector<Eigen::Isometry3d> ProbePoses() {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(0.4 * i + 0.2, Eigen::Vector3d(1, 0.5 * i, -0.3).normalized()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(0.02 * i, -0.01 * i, 0.15 - 0.03 * i);
    poses.push_back(pose);
  }
  return poses;
}

// The probe's obstacle: a 6 x 6 x 6 cm box whose centre sits at (0.5, 0, 0.38) in the base frame
// (mesh vertices in its own frame; tests/python repeats it).
TriangleMesh ProbeBox() {
  TriangleMesh mesh;
  mesh.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    mesh.vertices.row(i) << (i & 1 ? 0.03 : -0.03), (i & 2 ? 0.03 : -0.03), (i & 4 ? 0.03 : -0.03);
  mesh.faces.resize(12, 3);
  mesh.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7,
      5;
  return mesh;
}

// The probe cloud at (0.5, 0, 0.5) in the robot's base frame, as Plan and Frames observe it.
std::vector<Eigen::Vector3d> ProbeCloudInBase() {
  const std::vector<float> probe = ProbeCloud();
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i + 2 < probe.size(); i += 3)
    points.push_back(Eigen::Vector3d(probe[i], probe[i + 1], probe[i + 2]) + Eigen::Vector3d(0.5, 0, 0.5));
  return points;
}

int Plan(const std::string& path) {
  const std::unique_ptr<GraspField> field = LoadPlanningField({path}, "field_probe plan");
  const std::vector<Eigen::Vector3d> points = ProbeCloudInBase();
  const Eigen::Isometry3d base_from_box(Eigen::Translation3d(0.5, 0, 0.38));
  const CloudSample cloud = ObservedCloud(points, base_from_box);
  const SdfGrid sdf = BuildSdf(ProbeBox());
  Obstacle obstacle;
  obstacle.sdf = &sdf;
  obstacle.object_from_base = base_from_box.inverse();
  GraspPlanningProblem problem;
  problem.start.resize(9);
  problem.start << 0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04;
  problem.cloud = &cloud;
  problem.obstacle = &obstacle;
  GraspPlannerOptions options;
  options.iterations = 40;
  const PlanSummary plan = MakeGraspPlanner("ngdf", field.get(), options)->Plan(problem, Termination{});
  std::cout << std::setprecision(17) << "{\"status\": \"" << EnumName(plan.status) << "\", \"trajectory\": [";
  for (int t = 0; t < plan.trajectory.rows(); ++t)
    for (int j = 0; j < plan.trajectory.cols(); ++j) std::cout << (t + j ? ", " : "") << plan.trajectory(t, j);
  std::cout << "], \"cloud\": [";
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) std::cout << (i + size_t(k) ? ", " : "") << points[i][k];
  std::cout << "], \"field_distance\": " << plan.field_distance << ", \"min_clearance\": " << plan.min_clearance
            << ", \"final_grasp\": [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) std::cout << (r + c ? ", " : "") << plan.base_from_hand.matrix()(r, c);
  std::cout << "]}\n";
  return 0;
}

int Frames(const std::string& path) {
  const std::unique_ptr<GraspField> field = LoadPlanningField({path}, "field_probe frames");
  const std::vector<Eigen::Vector3d> points = ProbeCloudInBase();
  const CloudSample cloud = ObservedCloud(points);
  const FieldView view = ObserveForPlanning(*field, cloud, std::nullopt);
  const Eigen::Matrix3d axes = RevolutionAxes(cloud.points);
  std::cout << std::setprecision(17) << "{\"cloud\": [";
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) std::cout << (i + size_t(k) ? ", " : "") << points[i][k];
  std::cout << "], \"network_from_base\": [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) std::cout << (r + c ? ", " : "") << view.network_from_base.matrix()(r, c);
  std::cout << "], \"latent\": [";
  for (size_t i = 0; i < view.latent.size(); ++i) std::cout << (i ? ", " : "") << view.latent[i];
  std::cout << "], \"revolution_axes\": [";
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) std::cout << (r + c ? ", " : "") << axes(r, c);
  std::cout << "]}\n";
  return 0;
}

int Write(const std::string& path, CloudAxes cloud_axes) {
  ModelRecord record;
  record.info.frame = PoseFrame::kCloud;
  record.info.cloud_axes = cloud_axes;
  record.info.latent = LatentSource::kCached;
  record.info.rotation_encoding = RotationEncoding::kTwoColumn;
  record.info.tip_offset_m = kTipOffset;
  VnEncoderConfig encoder;
  encoder.neighbours = 8;
  encoder.hidden = 8;
  encoder.latent_channels = 4;
  encoder.blocks = 2;
  record.encoder = encoder;
  const ParameterVector<float> encoder_params = InitialVnEncoderParams(encoder, 7);
  record.encoder_params.assign(encoder_params.begin(), encoder_params.end());
  record.info.latent_dim = encoder.latent_dim();
  record.decoder.input_dim = record.info.input_dim();
  record.decoder.hidden_width = 32;
  record.decoder.hidden_layers = 3;
  record.decoder.weight_norm_layers.clear();
  record.decoder_params = InitialMlpParams(record.decoder, 11);
  WriteModelFile(path, record);
  return 0;
}

int Eval(const std::string& path) {
  const GraspField field = GraspField::Load(path);
  const std::vector<float> cloud = ProbeCloud();
  const std::vector<float> latent = field.Embed(cloud.data(), int64_t(cloud.size() / 3));
  GraspFieldEvaluator evaluator(field);
  evaluator.SetLatent(latent.data());
  std::cout << std::setprecision(17) << "{\"latent\": [";
  for (size_t i = 0; i < latent.size(); ++i) std::cout << (i ? ", " : "") << latent[i];
  std::cout << "], \"poses\": [";
  std::string distances, gradients;
  const std::vector<Eigen::Isometry3d> poses = ProbePoses();
  for (size_t p = 0; p < poses.size(); ++p) {
    std::cout << (p ? ", " : "") << "[";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) std::cout << (r + c ? ", " : "") << poses[p].matrix()(r, c);
    std::cout << "]";
  }
  std::cout << "], \"distances\": [";
  std::vector<Eigen::Matrix<double, 6, 1>> g(poses.size());
  for (size_t p = 0; p < poses.size(); ++p)
    std::cout << (p ? ", " : "") << evaluator.MeanDistanceWithWristGradient(poses[p], &g[p]);
  std::cout << "], \"gradients\": [";
  for (size_t p = 0; p < poses.size(); ++p) {
    std::cout << (p ? ", " : "") << "[";
    for (int k = 0; k < 6; ++k) std::cout << (k ? ", " : "") << g[p][k];
    std::cout << "]";
  }
  std::cout << "]}\n";
  return 0;
}

}  // namespace

// A shape encoder file at its initialisation, and its latent and occupancy logits of the probe.
int WriteEncoder(const std::string& path, bool frame_head) {
  EncoderFile file;
  file.encoder.neighbours = 8;
  file.encoder.hidden = 8;
  file.encoder.latent_channels = 4;
  file.encoder.blocks = 2;
  file.encoder.conv_pos_slope = 0.2;  // NDF's
  file.decoder.latent_channels = 4;
  file.decoder.width = 16;
  file.decoder.blocks = 1;
  file.state.params = InitialVnEncoderParams(file.encoder, 13);
  const ParameterVector<float> decoder_params = InitialOccupancyDecoderParams(file.decoder, 13);
  file.state.params.insert(file.state.params.end(), decoder_params.begin(), decoder_params.end());
  if (frame_head) {
    file.frame_head = true;
    file.frame_turn_categories = {"Mug"};
    for (int64_t i = 0; i < FrameHeadParameterCount(file.encoder); ++i)
      file.state.params.push_back(0.3f * std::cos(1.7f * float(i) + 0.4f));
  }
  file.state.first_moment.assign(file.state.params.size(), 0.0f);
  file.state.second_moment.assign(file.state.params.size(), 0.0f);
  file.stamp = "field_probe";
  file.total_steps = 1;
  file.train_objects = {"probe"};
  WriteEncoderFile(path, file);
  return 0;
}

int EvalEncoder(const std::string& path) {
  const EncoderFile file = ReadEncoderFile(path, false);
  const VnEncoderLayout encoder(file.encoder);
  const OccupancyDecoderLayout decoder(file.decoder);
  const std::vector<float> cloud = ProbeCloud();
  VnEncoderWorkspace<float> encoder_ws;
  OccupancyDecoderWorkspace<float> decoder_ws;
  std::vector<float> latent(size_t(encoder.config().latent_dim()));
  VnEncodeInference(encoder, file.state.params.data(), cloud.data(), int64_t(cloud.size() / 3), encoder_ws,
                    latent.data());
  // The first 16 probe points, as occupancy queries.
  std::vector<float> logits(16);
  OccupancyForward(decoder, file.state.params.data() + encoder.parameter_count(), latent.data(), cloud.data(), 16,
                   decoder_ws, logits.data());
  std::cout << std::setprecision(9) << "{\"latent\": [";
  for (size_t i = 0; i < latent.size(); ++i) std::cout << (i ? ", " : "") << latent[i];
  std::cout << "], \"logits\": [";
  for (size_t i = 0; i < logits.size(); ++i) std::cout << (i ? ", " : "") << logits[i];
  std::cout << "]}\n";
  return 0;
}

int main(int argc, char** argv) {
  const std::string usage = "usage: field_probe write|eval|plan|frames|write-encoder|eval-encoder FILE.h5\n";
  if (argc != 3) {
    std::cerr << usage;
    return 2;
  }
  try {
    const std::string command = argv[1];
    if (command == "write") return Write(argv[2], CloudAxes::kWorld);
    if (command == "write-revolution") return Write(argv[2], CloudAxes::kRevolution);
    if (command == "eval") return Eval(argv[2]);
    if (command == "plan") return Plan(argv[2]);
    if (command == "frames") return Frames(argv[2]);
    if (command == "write-encoder") return WriteEncoder(argv[2], false);
    if (command == "write-encoder-frame") return WriteEncoder(argv[2], true);
    if (command == "eval-encoder") return EvalEncoder(argv[2]);
  } catch (const std::exception& e) {
    std::cerr << "field_probe: " << e.what() << "\n";
    return 1;
  }
  std::cerr << usage;
  return 2;
}
