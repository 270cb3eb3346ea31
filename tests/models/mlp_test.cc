// The network layers: finite-difference gradient checks in double precision, PyTorch reference
// values (tests/data/mlp_fixture.h5, written by scripts/make_model_fixture.py), threading.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/hdf5_file.h"
#include "models/adam.h"
#include "models/mlp.h"

namespace ngdf {
namespace {

using MatrixD = Eigen::MatrixXd;

// A smooth scalar of the outputs (a fixed weighted sum), so the check sees no kinks but ReLU's.
double WeightedSum(const MatrixD& output, const MatrixD& weights, int64_t batch) {
  return (output.leftCols(batch).array() * weights.leftCols(batch).array()).sum();
}

struct GradientCheckResult {
  double worst_param_error = 0;
  double worst_input_error = 0;
};

// Central differences of WeightedSum against MlpBackward, relative to max(1e-6, |analytic|).
GradientCheckResult CheckGradients(const MlpConfig& config, int64_t batch, uint64_t seed) {
  const MlpLayout layout(config);
  ParameterVector<double> params(layout.parameter_count());
  InitializeMlp(layout, seed, params.data());
  // Gains away from the row norms and biases away from zero keep every chain-rule term alive.
  for (const auto& slot : layout.layers())
    if (slot.weight_norm)
      for (int64_t i = 0; i < slot.out; ++i) params[slot.gain + i] *= 0.5 + 0.1 * static_cast<double>(i % 7);
  MlpWorkspace<double> ws(layout, batch);
  std::mt19937 random(seed);
  std::normal_distribution<double> normal;
  for (int64_t i = 0; i < ws.input().size(); ++i) ws.input().data()[i] = normal(random);
  MatrixD weights(config.output_dim, batch);
  for (int64_t i = 0; i < weights.size(); ++i) weights.data()[i] = normal(random);
  const MatrixD input = ws.input();

  MlpForward(layout, params.data(), ws, batch);
  ws.output_grad().leftCols(batch) = weights;
  ParameterVector<double> grads(params.size());
  MlpBackward(layout, params.data(), ws, batch, grads.data(), true);
  const MatrixD input_grad = ws.input_grad().leftCols(batch);

  auto loss = [&] {
    MlpForward(layout, params.data(), ws, batch);
    return WeightedSum(ws.output(), weights, batch);
  };
  const double h = 1e-6;
  GradientCheckResult result;
  for (size_t i = 0; i < params.size(); ++i) {
    const double saved = params[i];
    params[i] = saved + h;
    const double up = loss();
    params[i] = saved - h;
    const double down = loss();
    params[i] = saved;
    const double numeric = (up - down) / (2 * h);
    result.worst_param_error =
        std::max(result.worst_param_error, std::abs(numeric - grads[i]) / std::max(1e-3, std::abs(grads[i])));
  }
  for (int64_t i = 0; i < input.size(); ++i) {
    ws.input() = input;
    ws.input().data()[i] += h;
    const double up = loss();
    ws.input().data()[i] -= 2 * h;
    const double down = loss();
    const double numeric = (up - down) / (2 * h);
    result.worst_input_error = std::max(result.worst_input_error, std::abs(numeric - input_grad.data()[i]) /
                                                                      std::max(1e-3, std::abs(input_grad.data()[i])));
  }
  return result;
}

MlpConfig SmallConfig(int hidden_layers, std::vector<int> weight_norm_layers, OutputActivation activation) {
  MlpConfig config;
  config.input_dim = 5;
  config.hidden_width = 7;
  config.hidden_layers = hidden_layers;
  config.output_dim = 6;
  config.weight_norm_layers = std::move(weight_norm_layers);
  config.output_activation = activation;
  return config;
}

TEST(MlpGradientTest, LinearLayerAlone) {
  const auto result = CheckGradients(SmallConfig(0, {}, OutputActivation::kNone), 4, 1);
  EXPECT_LT(result.worst_param_error, 1e-6);
  EXPECT_LT(result.worst_input_error, 1e-6);
}

TEST(MlpGradientTest, WeightNormalisedLinearLayer) {
  const auto result = CheckGradients(SmallConfig(0, {0}, OutputActivation::kNone), 4, 2);
  EXPECT_LT(result.worst_param_error, 1e-6);
  EXPECT_LT(result.worst_input_error, 1e-6);
}

TEST(MlpGradientTest, SoftplusOutput) {
  const auto result = CheckGradients(SmallConfig(0, {}, OutputActivation::kSoftplus), 4, 3);
  EXPECT_LT(result.worst_param_error, 1e-6);
  EXPECT_LT(result.worst_input_error, 1e-6);
}

TEST(MlpGradientTest, ReluHiddenLayersAndTheWholeNetwork) {
  // The original's shape: first layer plain, the rest (output included) normalised, softplus.
  const auto result = CheckGradients(SmallConfig(3, {1, 2, 3}, OutputActivation::kSoftplus), 6, 4);
  EXPECT_LT(result.worst_param_error, 1e-5);
  EXPECT_LT(result.worst_input_error, 1e-5);
}

TEST(MlpGradientTest, L1LossGradientIsSignOverCount) {
  MatrixD output(2, 3), target(2, 3), grad(2, 3);
  output << 0.1, 0.5, 0.2, 0.3, 0.0, 0.9;
  target << 0.2, 0.5, 0.1, 0.1, 0.4, 1.0;
  const double loss = L1Loss(output, target, 3, &grad);
  EXPECT_NEAR(loss, (0.1 + 0 + 0.1 + 0.2 + 0.4 + 0.1) / 6, 1e-12);
  // Finite differences away from the tie, and PyTorch's zero at the tie (0.5 vs 0.5).
  for (int64_t i = 0; i < output.size(); ++i) {
    if (output.data()[i] == target.data()[i]) {
      EXPECT_EQ(grad.data()[i], 0.0);
      continue;
    }
    MatrixD up = output, down = output;
    up.data()[i] += 1e-7;
    down.data()[i] -= 1e-7;
    const double numeric = (L1Loss<double>(up, target, 3, nullptr) - L1Loss<double>(down, target, 3, nullptr)) / 2e-7;
    EXPECT_NEAR(grad.data()[i], numeric, 1e-6);
  }
}

TEST(MlpTest, ConfigCheckNamesTheProblem) {
  MlpConfig config;
  config.weight_norm_layers = {9};
  EXPECT_NE(config.Check().find("weight_norm_layers"), std::string::npos);
  config.weight_norm_layers = {};
  config.hidden_width = 0;
  EXPECT_NE(config.Check().find("hidden_width"), std::string::npos);
  EXPECT_EQ(MlpConfig().Check(), "");
  // The original's decoder: 775 -> 8 x 512 -> 6.
  EXPECT_EQ(MlpLayout(MlpConfig()).forward_macs(), 775 * 512 + 7 * 512 * 512 + 512 * 6);
}

// Loads the fixture's parameters into our flat layout (torch's state-dict layout).
template <typename Scalar>
ParameterVector<Scalar> LoadTensors(const H5File& file, const std::string& group, const MlpLayout& layout) {
  ParameterVector<Scalar> values(layout.parameter_count(), Scalar(0));
  for (const auto& tensor : layout.tensors()) {
    Shape shape;
    const auto data = file.Read<double>(group + "/" + tensor.name, &shape);
    EXPECT_EQ(static_cast<int64_t>(data.size()), tensor.size()) << tensor.name;
    for (int64_t i = 0; i < tensor.size(); ++i) values[tensor.offset + i] = Scalar(data[i]);
  }
  return values;
}

MlpConfig FixtureConfig(const H5File& file) {
  MlpConfig config;
  config.input_dim = file.GetIntAttribute("", "input_dim");
  config.hidden_width = file.GetIntAttribute("", "hidden_width");
  config.hidden_layers = static_cast<int>(file.GetIntAttribute("", "hidden_layers"));
  config.output_dim = file.GetIntAttribute("", "output_dim");
  config.weight_norm_layers.clear();
  for (int64_t layer : file.Read<int64_t>("weight_norm_layers"))
    config.weight_norm_layers.push_back(static_cast<int>(layer));
  return config;
}

double RelativeError(double value, double reference) {
  return std::abs(value - reference) / std::max(1e-6, std::abs(reference));
}

// |ours - reference| / |reference| over one tensor (float rounding swamps single tiny entries).
template <typename Scalar>
double TensorError(const ParameterVector<Scalar>& ours, const ParameterVector<Scalar>& reference,
                   const ParameterTensor& tensor) {
  double difference = 0, norm = 0;
  for (int64_t i = tensor.offset; i < tensor.offset + tensor.size(); ++i) {
    difference += std::pow(double(ours[i]) - double(reference[i]), 2);
    norm += std::pow(double(reference[i]), 2);
  }
  return std::sqrt(difference) / std::max(1e-30, std::sqrt(norm));
}

template <typename Scalar>
void CompareWithPyTorch(double tolerance) {
  const H5File file(std::string(NGDF_SOURCE_DIR) + "/tests/data/mlp_fixture.h5", H5File::Mode::kRead);
  const MlpLayout layout(FixtureConfig(file));
  ParameterVector<Scalar> params = LoadTensors<Scalar>(file, "params", layout);
  Shape input_shape;
  const auto input = file.Read<double>("input", &input_shape);  // (batch, in) row-major = our columns
  const auto target = file.Read<double>("target");
  const int64_t batch = static_cast<int64_t>(input_shape[0]);
  const int64_t outputs = layout.config().output_dim;
  MlpWorkspace<Scalar> ws(layout, batch);
  for (size_t i = 0; i < input.size(); ++i) ws.input().data()[i] = Scalar(input[i]);
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> target_matrix(outputs, batch);
  for (size_t i = 0; i < target.size(); ++i) target_matrix.data()[i] = Scalar(target[i]);

  MlpForward(layout, params.data(), ws, batch);
  const auto output = file.Read<double>("output");
  for (size_t i = 0; i < output.size(); ++i) EXPECT_LT(RelativeError(ws.output().data()[i], output[i]), tolerance) << i;
  const double loss = L1Loss(ws.output(), target_matrix, batch, &ws.output_grad());
  EXPECT_LT(RelativeError(loss, file.ReadScalar<double>("loss")), tolerance);

  ParameterVector<Scalar> grads(params.size(), Scalar(0));
  MlpBackward(layout, params.data(), ws, batch, grads.data(), true);
  const ParameterVector<Scalar> reference_grads = LoadTensors<Scalar>(file, "grads", layout);
  for (const auto& tensor : layout.tensors())
    EXPECT_LT(TensorError(grads, reference_grads, tensor), tolerance) << "gradient of " << tensor.name;
  const auto input_grad = file.Read<double>("input_grad");
  // Norm-wise: float's absolute rounding dominates the smallest entries.
  Eigen::VectorXd ours(input_grad.size()), theirs(input_grad.size());
  for (size_t i = 0; i < input_grad.size(); ++i) ours[i] = ws.input_grad().data()[i], theirs[i] = input_grad[i];
  EXPECT_LT((ours - theirs).norm() / theirs.norm(), tolerance) << "input gradient";

  AdamOptions adam_options;
  adam_options.learning_rate = 1e-2;
  Adam<Scalar> adam(layout.parameter_count(), adam_options);
  for (int step = 1; step <= 2; ++step) {
    MlpForward(layout, params.data(), ws, batch);
    L1Loss(ws.output(), target_matrix, batch, &ws.output_grad());
    MlpBackward(layout, params.data(), ws, batch, grads.data(), false);
    adam.Update(params.data(), grads.data(), 0, layout.parameter_count(), step);
  }
  const ParameterVector<Scalar> reference_params = LoadTensors<Scalar>(file, "adam2", layout);
  for (const auto& tensor : layout.tensors())
    EXPECT_LT(TensorError(params, reference_params, tensor), tolerance) << tensor.name << " after two Adam steps";
}

TEST(MlpReferenceTest, MatchesPyTorchInDouble) { CompareWithPyTorch<double>(1e-9); }
TEST(MlpReferenceTest, MatchesPyTorchInFloat) { CompareWithPyTorch<float>(1e-5); }

TEST(MlpThreadingTest, TwoThreadsAgreeWithOneAndWithThemselves) {
  MlpConfig config = SmallConfig(3, {1, 2, 3}, OutputActivation::kSoftplus);
  config.hidden_width = 80;  // several 16-row blocks per member
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 7, params.data());
  auto run = [&](ThreadTeam* team) {
    MlpWorkspace<float> ws(layout, 12);
    ws.input().setConstant(0.3f);
    for (int64_t i = 0; i < ws.input().size(); ++i) ws.input().data()[i] += 0.01f * static_cast<float>(i % 13);
    MlpForward(layout, params.data(), ws, 12, team);
    ws.output_grad().setConstant(0.5f);
    ParameterVector<float> grads(params.size());
    MlpBackward(layout, params.data(), ws, 12, grads.data(), true, team);
    grads.insert(grads.end(), ws.input_grad().data(), ws.input_grad().data() + ws.input_grad().size());
    return grads;
  };
  ThreadTeam two(2);
  const auto single = run(nullptr);
  const auto first = run(&two);
  const auto second = run(&two);
  ASSERT_EQ(first.size(), second.size());
  for (size_t i = 0; i < first.size(); ++i) ASSERT_EQ(first[i], second[i]) << "element " << i << " of " << first.size();
  ASSERT_EQ(first.size(), single.size());
  for (size_t i = 0; i < single.size(); ++i) EXPECT_NEAR(first[i], single[i], 1e-5 * (1 + std::abs(single[i])));
}

TEST(ThreadTeamTest, SplitRowsCoversEveryRowOnce) {
  for (int64_t n : {0, 6, 16, 17, 512, 775}) {
    for (int parts : {1, 2, 3}) {
      int64_t next = 0;
      for (int member = 0; member < parts; ++member) {
        const auto [begin, end] = SplitRows(n, member, parts);
        EXPECT_EQ(begin, next);
        EXPECT_GE(end, begin);
        next = end;
      }
      EXPECT_EQ(next, n);
    }
  }
}

}  // namespace
}  // namespace ngdf
