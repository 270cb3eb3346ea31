// Adam (Kingma and Ba), the one implementation every optimiser in ngdf uses: the trainer and the
// encoder's pretraining (a flat parameter buffer with its moments, a range update so the thread
// team splits one step), the level-set descent and the trajectory optimiser (AdamUpdate on their
// own arrays). PyTorch 1.13's exact update order, so the trainer's steps match the original's.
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
  // Empty when usable, else what is wrong.
  std::string Check() const {
    if (!(learning_rate > 0) || !std::isfinite(learning_rate)) return "the learning rate must be a positive number";
    if (!(beta1 >= 0 && beta1 < 1) || !(beta2 >= 0 && beta2 < 1)) return "beta1 and beta2 must lie in [0, 1)";
    if (!(epsilon > 0) || !std::isfinite(epsilon)) return "epsilon must be a positive number";
    return "";
  }
};

// One Adam step `step` (1-based) on n values: the moments m, v and the parameters p move in
// place, at learning_rate x learning_rate_scale. PyTorch's order: the step size lr / (1 -
// beta1^t), the denominator sqrt(v) / sqrt(1 - beta2^t) + epsilon.
template <typename Scalar>
void AdamUpdate(const AdamOptions& options, int64_t step, double learning_rate_scale, const Scalar* g, Scalar* m,
                Scalar* v, Scalar* p, int64_t n) {
  const double bias_correction1 = 1.0 - std::pow(options.beta1, static_cast<double>(step));
  const double bias_correction2 = 1.0 - std::pow(options.beta2, static_cast<double>(step));
  const Scalar step_size = Scalar(options.learning_rate * learning_rate_scale / bias_correction1);
  const Scalar correction2_sqrt = Scalar(std::sqrt(bias_correction2));
  const Scalar beta1 = Scalar(options.beta1), beta2 = Scalar(options.beta2);
  const Scalar one_minus_beta1 = Scalar(1.0 - options.beta1), one_minus_beta2 = Scalar(1.0 - options.beta2);
  const Scalar epsilon = Scalar(options.epsilon);
  // Eigen arrays so the square root and division vectorise (std::sqrt in a loop does not
  // under errno semantics); the expression order is PyTorch's.
  using Array = Eigen::Array<Scalar, Eigen::Dynamic, 1>;
  Eigen::Map<Array> pm(p, n), mm(m, n), vm(v, n);
  const Eigen::Map<const Array> gm(g, n);
  mm = mm * beta1 + one_minus_beta1 * gm;
  vm = vm * beta2 + one_minus_beta2 * gm * gm;
  pm = pm - step_size * (mm / (vm.sqrt() / correction2_sqrt + epsilon));
}

template <typename Scalar>
class Adam {
 public:
  Adam(int64_t parameter_count, const AdamOptions& options)
      : options_(options), first_moment_(parameter_count, Scalar(0)), second_moment_(parameter_count, Scalar(0)) {}

  // Step `step` (1-based) on params[begin, end), at learning_rate x learning_rate_scale (a
  // schedule's factor; 1 leaves the bytes of a constant rate unchanged).
  void Update(Scalar* params, const Scalar* grads, int64_t begin, int64_t end, int64_t step,
              double learning_rate_scale = 1.0) {
    AdamUpdate(options_, step, learning_rate_scale, grads + begin, first_moment_.data() + begin,
               second_moment_.data() + begin, params + begin, end - begin);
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
