#include "stages/relabel/relabel.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/thread_pool.h"
#include "io/object_file.h"
#include "pipeline/recipe.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {
namespace fs = std::filesystem;

std::string RelabelOptions::Check() const {
  const ShakeTestOptions& s = shake;
  if (!(s.object_mass_kg > 0)) return "'object_mass_kg' must be > 0";
  if (s.object_friction < 0 || s.pad_friction < 0 || s.restitution < 0 || s.torsional_friction_m < 0 ||
      s.pad_rolling_friction < 0 || s.object_rolling_friction < 0 || s.object_spinning_friction < 0)
    return "frictions, restitution and 'torsional_friction_m' must be >= 0";
  if (!(s.finger_force_n > 0) || !(s.finger_mass_kg > 0) || !(s.closing_speed_mps > 0))
    return "'finger_force_n', 'finger_mass_kg' and 'closing_speed_mps' must be > 0";
  if (!(s.timestep_s > 0) || s.timestep_s > 0.01) return "'timestep_s' must be in (0, 0.01]";
  if (s.solver_iterations < 1) return "'solver_iterations' must be >= 1";
  if (s.close_steps < 1 || s.linear_steps < 1 || s.rotational_steps < 1 || s.linear2_steps < 1)
    return "step counts must be >= 1";
  if (!(s.voxel_m > 0.0005) || s.voxel_m > 0.02) return "'voxel_m' must be in (0.0005, 0.02]";
  if (s.min_opening_m < 0 || !(s.max_slip_m > 0) || !(s.max_angular_slip_rad > 0))
    return "'min_opening_m' must be >= 0, 'max_slip_m' and 'max_angular_slip_rad' > 0";
  if (s.hand_position_gain < 0 || s.hand_position_gain > 1) return "'hand_position_gain' must be in [0, 1]";
  if (!(s.arm_position_gain > 0) || s.arm_position_gain > 1) return "'arm_position_gain' must be in (0, 1]";
  if (!(s.arm_velocity_gain >= 0) || s.arm_velocity_gain > 1) return "'arm_velocity_gain' must be in [0, 1]";
  if (!(s.arm_force_n > 0) || !std::isfinite(s.arm_force_n)) return "'arm_force_n' must be finite and > 0";
  if (checkpoint_every < 1) return "'checkpoint_every' must be >= 1";
  return "";
}

LabelsRecord RelabelObject(const ObjectRecord& object, const ShakeTestOptions& options, ThreadPool& pool,
                           LabelsRecord labels, int checkpoint_every,
                           const std::function<void(const LabelsRecord&)>& checkpoint,
                           const CancellationToken* cancel) {
  const size_t n = object.object_from_grasp.size();
  if (labels.success.size() != n) {
    labels = LabelsRecord{};
    labels.success.assign(n, 0);
    labels.phase.assign(n, 0);
    labels.slip_m.assign(n, 0.0f);
    labels.opening_m.assign(n, 0.0f);
    labels.done.assign(n, 0);
  }
  labels.object_id = object.object_id;
  labels.object_file = "../ingest/" + object.object_id + ".h5";
  labels.source_labels = object.source_labels;
  std::vector<int64_t> todo;
  for (size_t g = 0; g < n; ++g)
    if (!labels.done[g]) todo.push_back(int64_t(g));
  if (todo.empty()) return labels;
  // One tester (one Bullet world) per worker; each grasp gets a fresh world inside Test().
  std::vector<std::unique_ptr<ShakeTester>> testers(static_cast<size_t>(pool.size()));
  for (auto& tester : testers) tester = std::make_unique<ShakeTester>(object.mesh, DefaultFrankaHand(), options);
  for (size_t begin = 0; begin < todo.size(); begin += size_t(checkpoint_every)) {
    const size_t end = std::min(todo.size(), begin + size_t(checkpoint_every));
    pool.ParallelFor(
        int64_t(end - begin),
        [&](int64_t i, int worker) {
          const size_t g = size_t(todo[begin + size_t(i)]);
          const ShakeResult result = testers[size_t(worker)]->Test(object.object_from_grasp[g]);
          labels.success[g] = result.success();
          labels.phase[g] = static_cast<int8_t>(result.phase);
          labels.slip_m[g] = float(result.slip_m);
          labels.opening_m[g] = float(result.opening_m);
          labels.done[g] = 1;
        },
        cancel);
    if (end < todo.size() && checkpoint) checkpoint(labels);
  }
  return labels;
}

nlohmann::json SummarizeLabels(const LabelsRecord& labels) {
  nlohmann::json phases = nlohmann::json::object();
  int64_t successes = 0;
  for (size_t g = 0; g < labels.phase.size(); ++g) {
    phases[PhaseName(labels.phase[g])] = phases.value(PhaseName(labels.phase[g]), 0) + 1;
    successes += labels.success[g];
  }
  nlohmann::json summary = {{"grasps", labels.success.size()}, {"bullet_positives", successes}, {"phases", phases}};
  if (!labels.source_labels.empty()) {
    int64_t table[2][2] = {{0, 0}, {0, 0}};
    for (size_t g = 0; g < labels.success.size(); ++g) table[labels.source_labels[g] != 0][labels.success[g] != 0] += 1;
    summary["flex_table"] = {{"flex_fail_bullet_fail", table[0][0]},
                             {"flex_fail_bullet_success", table[0][1]},
                             {"flex_success_bullet_fail", table[1][0]},
                             {"flex_success_bullet_success", table[1][1]}};
  }
  return summary;
}

RelabelOptions RecipeRelabelOptions(const StageContext& context) {
  return ReadStageSection<RelabelOptions>(*context.recipe, "relabel");
}

nlohmann::json RelabelStage::RunItem(const StageContext& context, const StageItem& item) {
  ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  UseGraspSource(context, options_.grasps, object);
  // A partial file from a killed run is trusted only if it was made by this configuration from
  // these inputs.
  const fs::path partial_path = context.stage_dir / (item.id + ".partial.h5");
  const std::string stamp = context.fingerprint + "/" + HexDigest(item.input_hash);
  LabelsRecord resumed;
  int64_t resumed_after = 0;  // grasps a partial file had labelled
  if (fs::exists(partial_path) && !context.force) {
    try {
      std::vector<std::pair<std::string, std::string>> attributes;
      LabelsRecord partial = ReadLabelsFile(partial_path, &attributes);
      const bool matches = std::any_of(attributes.begin(), attributes.end(),
                                       [&](const auto& a) { return a.first == "resume_stamp" && a.second == stamp; });
      if (matches && partial.success.size() == object.object_from_grasp.size()) {
        int64_t done = 0;
        for (int8_t d : partial.done) done += d;
        LOG_INFO("relabel: " << item.id << ": resuming after " << done << " grasps");
        resumed = std::move(partial);
        resumed_after = done;
      }
    } catch (const InputError& e) {
      LOG_WARNING("relabel: ignoring unreadable partial file " << partial_path.string() << ": " << e.what());
    }
  }
  auto save_partial = [&](const LabelsRecord& labels) {
    CommitFileAtomic(partial_path, [&](const fs::path& temporary) {
      WriteLabelsFile(temporary, labels, {{"resume_stamp", stamp}});
    });
    FaultPoint("relabel_checkpoint");
  };
  LabelsRecord labels = RelabelObject(object, options_.shake, *context.pool, std::move(resumed),
                                      options_.checkpoint_every, save_partial, context.cancel);
  labels.grasp_source = EnumName(options_.grasps);
  CommitFileAtomic(context.ItemPath(item.id), [&](const fs::path& temporary) { WriteLabelsFile(temporary, labels); });
  std::error_code ignored;
  fs::remove(partial_path, ignored);
  nlohmann::json summary = SummarizeLabels(labels);
  summary["resumed_after_grasps"] = resumed_after;
  return summary;
}

std::unique_ptr<Stage> MakeRelabelStage() { return std::make_unique<RelabelStage>(); }

}  // namespace ngdf
