// Why an iterative solver stopped: the trajectory optimiser's and the level set's pose descent's
// one status (a planner's verdict on its plan is GraspPlanStatus, planner/grasp_planner.h).
#pragma once

#include "core/enum_names.h"

namespace ngdf {

enum class SolverStatus {
  kIterationLimit,  // ran every iteration (step) it was given
  kConverged,       // its convergence test passed (the optimiser: goal cost under goal_tolerance;
                    // the descent: predicted distance under tolerance_m)
  kCancelled,       // the cancellation token was set; the result is where it stood
  kTimeLimit,       // the deadline passed
};
template <>
struct EnumTable<SolverStatus> {
  static constexpr std::pair<SolverStatus, const char*> kNames[] = {{SolverStatus::kIterationLimit, "iteration_limit"},
                                                                    {SolverStatus::kConverged, "converged"},
                                                                    {SolverStatus::kCancelled, "cancelled"},
                                                                    {SolverStatus::kTimeLimit, "time_limit"}};
};

}  // namespace ngdf
