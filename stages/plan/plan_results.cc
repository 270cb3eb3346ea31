#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/atomic_file.h"
#include "core/log.h"
#include "core/strings.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"
#include "io/schema.h"
#include "stages/plan/plan_trials.h"
#include "viz/reach_picture.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

// Counts of one (object or all, variant) cell of the tables.
struct Tally {
  int trials = 0, successes = 0, shaken = 0, executed = 0;
  int outcomes[6] = {0, 0, 0, 0, 0, 0};
  double field_distance = 0, plan_seconds = 0;
  int planned = 0;
  void Add(const TrialResult& r) {
    ++trials;
    successes += r.outcome == TrialOutcome::kSuccess;
    executed += r.trajectory.size() > 0 && r.executed == TrialOutcome::kSuccess;
    shaken += r.trajectory.size() > 0 && r.shake == ShakePhase::kSuccess;
    ++outcomes[int(r.outcome)];
    plan_seconds += r.plan_seconds;
    if (r.field_distance >= 0) {
      field_distance += r.field_distance;
      ++planned;
    }
  }
};

bool PoseKnown(const PlanRun& s, PlanVariant variant) {
  if (variant == PlanVariant::kO1 || variant == PlanVariant::kNgdfKnownAxes) return true;
  const GraspFieldInfo& info = s.field->info();
  return info.frame == PoseFrame::kObject || info.cloud_axes == CloudAxes::kObject;
}

void TableRow(const std::string& name, const std::string& variant, bool pose_known, const Tally& t,
              std::ostringstream& md, std::ostringstream& csv) {
  const double rate = t.trials ? double(t.successes) / t.trials : 0;
  const double distance = t.planned ? t.field_distance / t.planned : -1.0;
  char line[512];
  std::snprintf(line, sizeof(line), "| %s | %s%s | %d/%d = %.3f | %d / %d / %d / %d / %d | %d/%d | %d/%d | %.4f |\n",
                name.c_str(), variant.c_str(), pose_known ? " (pose known)" : "", t.successes, t.trials, rate,
                t.outcomes[1], t.outcomes[2], t.outcomes[3], t.outcomes[4], t.outcomes[5], t.executed, t.trials,
                t.shaken, t.trials, distance);
  md << line;
  csv << name << ',' << variant << ',' << (pose_known ? 1 : 0) << ',' << t.trials << ',' << t.successes << ',' << rate;
  for (int k = 1; k < 6; ++k) csv << ',' << t.outcomes[k];
  csv << ',' << t.executed << ',' << t.shaken << ',' << distance << '\n';
}

// Planning times vary from run to run, so they live apart from the reproducible tables.
void TimingRow(const std::string& name, const std::string& variant, const Tally& t, std::ostringstream& md) {
  char line[256];
  std::snprintf(line, sizeof(line), "| %s | %s | %d | %.3f |\n", name.c_str(), variant.c_str(), t.trials,
                t.trials ? t.plan_seconds / t.trials : 0.0);
  md << line;
}

void WriteTrials(H5File& file, const PlanRun& s, const std::vector<std::vector<TrialResult>>& results) {
  const size_t per_object = size_t(s.options.trials);
  const int waypoints = 30, dof = s.robot.model.dof();
  for (size_t o = 0; o < s.objects.size(); ++o) {
    const std::string group = "objects/" + s.objects[o].id + "/";
    std::vector<double> poses(per_object * 16);
    for (size_t t = 0; t < per_object; ++t)
      IsometryToRowMajor(s.trials[o * per_object + t].cloud.world_from_object, &poses[t * 16]);
    file.Write<double>(group + "base_from_object", poses, {per_object, 4, 4});
    for (size_t v = 0; v < s.variants.size(); ++v) {
      const std::string g = group + EnumName(s.variants[v]) + "/";
      std::vector<int8_t> outcome, executed, status, ik, shake;
      std::vector<double> distance, clearance, pushed, spread;
      std::vector<int64_t> closing;
      std::vector<double> trajectories(per_object * waypoints * size_t(dof), std::nan(""));
      for (size_t t = 0; t < per_object; ++t) {
        const TrialResult& r = results[v][o * per_object + t];
        outcome.push_back(int8_t(r.outcome));
        executed.push_back(r.trajectory.size() ? int8_t(r.executed) : int8_t(-1));
        status.push_back(int8_t(r.status));
        ik.push_back(r.ik_ok);
        shake.push_back(r.trajectory.size() ? int8_t(r.shake) : int8_t(-1));
        distance.push_back(r.field_distance);
        clearance.push_back(r.min_clearance);
        pushed.push_back(r.pushed_m);
        spread.push_back(r.member_spread);
        closing.push_back(r.closing_points);
        for (int w = 0; w < r.trajectory.rows(); ++w)
          for (int i = 0; i < dof; ++i)
            trajectories[(t * waypoints + size_t(w)) * size_t(dof) + size_t(i)] = r.trajectory(w, i);
      }
      file.Write<int8_t>(g + "outcome", outcome, {per_object});
      file.Write<int8_t>(g + "executed_outcome", executed, {per_object});
      file.Write<int8_t>(g + "planner_status", status, {per_object});
      file.Write<int8_t>(g + "ik_ok", ik, {per_object});
      file.Write<int8_t>(g + "shake_phase", shake, {per_object});
      file.Write<double>(g + "field_distance_m", distance, {per_object});
      file.Write<double>(g + "min_clearance_m", clearance, {per_object});
      file.Write<double>(g + "pushed_m", pushed, {per_object});
      file.Write<double>(g + "member_spread_m", spread, {per_object});
      file.Write<int64_t>(g + "closing_points", closing, {per_object});
      file.Write<double>(g + "trajectory", trajectories, {per_object, size_t(waypoints), size_t(dof)});
    }
  }
}

// One trial's picture: the arm at four waypoints, the object's mesh and the cloud, in the base frame.
void DrawTrial(const fs::path& path, const PlanRun& s, RobotData* data, const Trial& trial, const TrialResult& r,
               const std::string& title) {
  WriteReachPicturePng(
      path, ReachPictureOf(title, s.objects[size_t(trial.object)].object.mesh, trial.cloud,
                           RobotSpheresAt(r.trajectory, {0, 10, 20, 29}, data), r.outcome == TrialOutcome::kSuccess));
}

void DrawPictures(const StageContext& context, const PlanRun& s, const std::vector<std::vector<TrialResult>>& results) {
  const size_t per_object = size_t(s.options.trials);
  RobotData data(s.robot.model);
  for (size_t o = 0; o < s.objects.size(); ++o)
    for (size_t t = 0; t < std::min(per_object, size_t(s.options.pictures)); ++t)
      for (size_t v = 0; v < s.variants.size(); ++v) {
        const TrialResult& r = results[v][o * per_object + t];
        if (r.trajectory.size() == 0) continue;
        const std::string variant = EnumName(s.variants[v]);
        DrawTrial(
            context.stage_dir / ("reach_" + s.objects[o].id + "_" + std::to_string(t) + "_" + variant + ".png"), s,
            &data, s.trials[o * per_object + t], r,
            s.objects[o].id.substr(0, 40) + " trial " + std::to_string(t) + " " + variant + ": " + EnumName(r.outcome));
      }
}

}  // namespace

nlohmann::json WritePlanResults(const StageContext& context, const PlanRun& s, const std::vector<fs::path>& members,
                                const std::vector<std::vector<TrialResult>>& results) {
  DrawPictures(context, s, results);
  std::ostringstream md, csv;
  md << "| object | planner | success | failures: ik / collision / closing / lift / not converged | execution "
        "success, every plan executed | final grasp passes the shake test | final field distance (m) |\n"
        "|---|---|---|---|---|---|---|\n";
  csv << "object,planner,pose_known,trials,successes,execution_success,ik,collision,closing,lift,not_converged,"
         "executed_successes,shake_test_successes,field_distance_m\n";
  std::ostringstream timing, timing_csv;
  timing << "| object | planner | trials | planning time per plan (s) |\n|---|---|---|---|\n";
  timing_csv << "object,planner,trial,plan_seconds\n";
  nlohmann::json summary = nlohmann::json::object();
  const size_t per_object = size_t(s.options.trials);
  for (size_t v = 0; v < s.variants.size(); ++v) {
    Tally all;
    for (size_t o = 0; o < s.objects.size(); ++o) {
      Tally one;
      for (size_t t = 0; t < per_object; ++t) one.Add(results[v][o * per_object + t]);
      for (size_t t = 0; t < per_object; ++t) {
        all.Add(results[v][o * per_object + t]);
        timing_csv << s.objects[o].id << ',' << EnumName(s.variants[v]) << ',' << t << ','
                   << results[v][o * per_object + t].plan_seconds << '\n';
      }
      TableRow(s.objects[o].id, EnumName(s.variants[v]), PoseKnown(s, s.variants[v]), one, md, csv);
      TimingRow(s.objects[o].id, EnumName(s.variants[v]), one, timing);
    }
    if (s.objects.size() > 1) {
      TableRow("all", EnumName(s.variants[v]), PoseKnown(s, s.variants[v]), all, md, csv);
      TimingRow("all", EnumName(s.variants[v]), all, timing);
    }
    summary[EnumName(s.variants[v])] = {{"execution_success", all.trials ? double(all.successes) / all.trials : 0},
                                        {"trials", all.trials},
                                        {"plan_seconds", all.trials ? all.plan_seconds / all.trials : 0}};
  }
  CommitFileAtomic(context.stage_dir / "plan.h5", [&](const fs::path& temporary) {
    H5File file = CreateSchemaFile(temporary, "ngdf.plan", 2);
    std::string member_list;
    for (const fs::path& member : members) member_list += member.string() + "\n";
    file.SetAttribute("", "models", member_list);
    file.SetAttribute("", "oracle_models", Join(PathStrings(s.options.oracle_models), "\n"));
    std::vector<std::string> names;
    for (PlanVariant v : s.variants) names.push_back(EnumName(v));
    file.SetAttribute("", "variants", Join(names, ","));
    file.SetAttribute("", "trials", s.options.trials);
    file.SetAttribute("", "iterations", s.options.planner.iterations);
    file.SetAttribute("", "restarts", s.options.planner.restarts);
    file.SetAttribute("", "outcomes", std::string("0 success, 1 ik, 2 collision, 3 closing, 4 lift, 5 not_converged"));
    std::string statuses;
    for (const auto& [status, name] : EnumTable<GraspPlanStatus>::kNames)
      statuses += (statuses.empty() ? "" : ", ") + std::to_string(int(status)) + " " + name;
    file.SetAttribute("", "planner_statuses", statuses);
    WriteTrials(file, s, results);
  });
  WriteFileAtomic(context.stage_dir / "table.csv", csv.str());
  WriteFileAtomic(context.stage_dir / "table.md", md.str());
  WriteFileAtomic(context.stage_dir / "timing.csv", timing_csv.str());
  WriteFileAtomic(context.stage_dir / "timing.md", timing.str());
  LOG_INFO("plan (" << s.options.trials << " orientations per object, " << s.options.planner.iterations
                    << " iterations per plan):\n"
                    << md.str() << timing.str());
  return summary;
}

}  // namespace ngdf
