// Adam (Kingma and Ba) over a flat parameter buffer, with PyTorch 1.13's exact update order so
// our steps match the original's optimiser. Moments live beside the parameters; a range update
// lets the thread team split one step.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "models/mlp.h"

namespace ngdf {

// The learning rate over a run.
enum class LearningRateSchedule {
  kConstant,  // the original's
  kCosine,    // half a cosine from the learning rate at the first step to 0 after the last
};
template <>
struct EnumTable<LearningRateSchedule> {
  static constexpr std::pair<LearningRateSchedule, const char*> kNames[] = {
      {LearningRateSchedule::kConstant, "constant"}, {LearningRateSchedule::kCosine, "cosine"}};
};

// The factor on the learning rate at 0-based `step` of `total_steps`: 1, or cosine annealing to 0
// (PyTorch's CosineAnnealingLR, eta_min 0, stepped per batch). A function of the step alone, so
// a resumed run takes the same rates.
inline double LearningRateScale(LearningRateSchedule schedule, int64_t step, int64_t total_steps) {
  if (schedule == LearningRateSchedule::kConstant || total_steps <= 0) return 1.0;
  return 0.5 * (1.0 + std::cos(M_PI * static_cast<double>(step) / static_cast<double>(total_steps)));
}

struct AdamOptions {
  double learning_rate = 1e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  std::string Check() const;
};

template <typename Scalar>
class Adam {
 public:
  Adam(int64_t parameter_count, const AdamOptions& options)
      : options_(options), first_moment_(parameter_count, Scalar(0)), second_moment_(parameter_count, Scalar(0)) {}

  // Step `step` (1-based) on params[begin, end), at learning_rate x learning_rate_scale (a
  // schedule's factor; 1 leaves the bytes of a constant rate unchanged).
  void Update(Scalar* params, const Scalar* grads, int64_t begin, int64_t end, int64_t step,
              double learning_rate_scale = 1.0) {
    const double bias_correction1 = 1.0 - std::pow(options_.beta1, static_cast<double>(step));
    const double bias_correction2 = 1.0 - std::pow(options_.beta2, static_cast<double>(step));
    const Scalar step_size = Scalar(options_.learning_rate * learning_rate_scale / bias_correction1);
    const Scalar correction2_sqrt = Scalar(std::sqrt(bias_correction2));
    const Scalar beta1 = Scalar(options_.beta1), beta2 = Scalar(options_.beta2);
    const Scalar one_minus_beta1 = Scalar(1.0 - options_.beta1), one_minus_beta2 = Scalar(1.0 - options_.beta2);
    const Scalar epsilon = Scalar(options_.epsilon);
    // Eigen arrays so the square root and division vectorise (std::sqrt in a loop does not
    // under errno semantics); the expression order is PyTorch's.
    using Array = Eigen::Array<Scalar, Eigen::Dynamic, 1>;
    const int64_t n = end - begin;
    Eigen::Map<Array> p(params + begin, n), m(first_moment_.data() + begin, n), v(second_moment_.data() + begin, n);
    const Eigen::Map<const Array> g(grads + begin, n);
    m = m * beta1 + one_minus_beta1 * g;
    v = v * beta2 + one_minus_beta2 * g * g;
    p = p - step_size * (m / (v.sqrt() / correction2_sqrt + epsilon));
  }

  const AdamOptions& options() const { return options_; }
  ParameterVector<Scalar>& first_moment() { return first_moment_; }
  ParameterVector<Scalar>& second_moment() { return second_moment_; }
  const ParameterVector<Scalar>& first_moment() const { return first_moment_; }
  const ParameterVector<Scalar>& second_moment() const { return second_moment_; }

 private:
  AdamOptions options_;
  ParameterVector<Scalar> first_moment_;
  ParameterVector<Scalar> second_moment_;
};

}  // namespace ngdf
