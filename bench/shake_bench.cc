// Shake-test benchmark and agreement: grasp tests per second on an ACRONYM object with 1 and 2
// threads, and the 2x2 table against its FleX labels.
//   build/bench/shake_bench [ACRONYM_ROOT] [GRASPS] [OBJECT_STEM] [key=value ...]
// offsets=K offset_mm=S: each grasp that holds is tested again at K copies moved as the filter's
// robustness test moves them (S mm and S / 100 rad per axis); the dump gains how many held.
// arm=1: the Featherstone Panda instead of the floating hand (arm_gain, arm_force: its motors).
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

#include "bench/bench_util.h"
#include "core/thread_pool.h"
#include "physics/grasp_filter.h"
#include "physics/shake.h"

using namespace ngdf;

int main(int argc, char** argv) {
  const std::filesystem::path root =
      argc > 1 && argv[1][0] != 0 ? std::filesystem::path(argv[1]) : bench::DefaultAcronymRoot();
  const int grasps = argc > 2 ? std::atoi(argv[2]) : 200;
  const std::string stem =
      argc > 3 && argv[3][0] ? argv[3] : "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903";
  ShakeTestOptions options;
  std::vector<int> thread_counts{1, 2};
  std::string dump_path;     // per grasp: FleX label, phase, slip (m), angular slip (rad), offset copies held
  FilterOptions robustness;  // robust_offsets 0: no offset copies unless asked
  for (int i = 4; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq);
    if (key == "dump") {
      dump_path = kv.substr(eq + 1);
      continue;
    }
    const double value = std::atof(kv.c_str() + eq + 1);
    if (key == "offsets")
      robustness.robust_offsets = int(value);
    else if (key == "offset_mm") {
      robustness.robust_position_sigma_m = value / 1000;
      robustness.robust_rotation_sigma_rad = value / 100;
    } else if (key == "force")
      options.finger_force_n = value;
    else if (key == "finger_mass")
      options.finger_mass_kg = value;
    else if (key == "voxel")
      options.voxel_m = value;
    else if (key == "iterations")
      options.solver_iterations = int(value);
    else if (key == "mass")
      options.object_mass_kg = value;
    else if (key == "speed")
      options.closing_speed_mps = value;
    else if (key == "slip")
      options.max_slip_m = value;
    else if (key == "gain")
      options.hand_position_gain = value;
    else if (key == "angular_slip")
      options.max_angular_slip_rad = value;
    else if (key == "threads")
      thread_counts = {int(value)};
    else if (key == "dt") {
      const double scale = options.timestep_s / value;
      options.timestep_s = value;
      options.close_steps = int(options.close_steps * scale);
      options.linear_steps = int(options.linear_steps * scale);
      options.linear2_steps = int(options.linear2_steps * scale);
      options.rotational_steps = int(options.rotational_steps * scale);
    } else if (key == "lin_steps")
      options.linear_steps = int(value), options.linear2_steps = 2 * int(value);
    else if (key == "rot_steps")
      options.rotational_steps = int(value);
    else if (key == "close_steps")
      options.close_steps = int(value);
    else if (key == "friction")
      options.object_friction = value;
    else if (key == "torsion")
      options.torsional_friction_m = value;
    else if (key == "rolling")
      options.pad_rolling_friction = value;
    else if (key == "object_rolling")
      options.object_rolling_friction = value;
    else if (key == "object_spinning")
      options.object_spinning_friction = value;
    else if (key == "arm")
      options.hand = value > 0 ? ShakeHand::kArm : ShakeHand::kFloating;
    else if (key == "arm_gain")
      options.arm_position_gain = value;
    else if (key == "arm_force")
      options.arm_force_n = value;
    else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return 2;
    }
  }
  const ObjectRecord object = bench::LoadAcronymObject(root, stem);
  const int n = std::min<int>(grasps, int(object.object_from_grasp.size()));
  std::printf("%s\nobject %s: %lld faces, %d grasps\n", bench::MachineLine().c_str(), stem.c_str(),
              static_cast<long long>(object.mesh.num_faces()), n);
  for (int threads : thread_counts) {
    ThreadPool pool(threads);
    std::vector<std::unique_ptr<ShakeTester>> testers(static_cast<size_t>(pool.size()));
    const double build_start = bench::Now();
    for (auto& tester : testers) tester = std::make_unique<ShakeTester>(object.mesh, DefaultFrankaHand(), options);
    const double build_seconds = bench::Now() - build_start;
    std::vector<ShakeResult> results(static_cast<size_t>(n));
    const double start = bench::Now();
    pool.ParallelFor(n, [&](int64_t g, int worker) {
      results[size_t(g)] = testers[size_t(worker)]->Test(object.object_from_grasp[size_t(g)]);
    });
    const double seconds = bench::Now() - start;
    std::vector<int32_t> held(static_cast<size_t>(n), -1);
    if (robustness.robust_offsets > 0) {
      std::vector<Eigen::Isometry3d> holding;
      std::vector<int32_t> index;
      for (int g = 0; g < n; ++g)
        if (results[size_t(g)].success()) holding.push_back(object.object_from_grasp[size_t(g)]), index.push_back(g);
      const std::vector<int32_t> counts = CountOffsetsHeld(object.mesh, holding, index, robustness, options, 0, pool);
      for (size_t i = 0; i < index.size(); ++i) held[size_t(index[i])] = counts[i];
    }
    int table[2][2] = {{0, 0}, {0, 0}};
    std::map<std::string, int> phases;
    for (int g = 0; g < n; ++g) {
      table[object.source_labels[size_t(g)]][results[size_t(g)].success()] += 1;
      phases[ToString(results[size_t(g)].phase)] += 1;
    }
    const int flex_pos = table[1][0] + table[1][1], flex_neg = table[0][0] + table[0][1];
    std::printf("threads=%d: %.1f grasp tests/s (%d shell boxes, built in %.3f s)\n", threads, n / seconds,
                int(testers[0]->shell_boxes()), build_seconds);
    std::printf("  P(bullet success | FleX success) = %.3f (%d/%d), P(bullet success | FleX failure) = %.3f (%d/%d)\n",
                flex_pos ? double(table[1][1]) / flex_pos : 0.0, table[1][1], flex_pos,
                flex_neg ? double(table[0][1]) / flex_neg : 0.0, table[0][1], flex_neg);
    std::printf("  phases:");
    for (const auto& [phase, count] : phases) std::printf(" %s %d", phase.c_str(), count);
    if (!dump_path.empty()) {
      FILE* dump = std::fopen(dump_path.c_str(), "a");
      for (int g = 0; g < n; ++g)
        std::fprintf(dump, "%s %d %d %d %.5f %.5f %d\n", stem.c_str(), g, int(object.source_labels[size_t(g)]),
                     int(results[size_t(g)].phase), results[size_t(g)].slip_m, results[size_t(g)].angular_slip_rad,
                     int(held[size_t(g)]));
      std::fclose(dump);
    }
    std::printf("\nRESULT shake_tests_per_s_t%d %.2f grasps/s\n", threads, n / seconds);
  }
  return 0;
}
