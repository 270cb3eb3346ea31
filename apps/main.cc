// The `ngdf` command: one binary, one subcommand per job. Exceptions become exit codes here.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/capture.h"
#include "apps/eval_encoder.h"
#include "apps/inspect.h"
#include "core/allocator.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/strings.h"
#include "core/thread_pool.h"
#include "core/version.h"
#include "distributed/communicator.h"
#include "io/hdf5_file.h"
#include "pipeline/runner.h"
#include "planner/grasp_planner.h"
#include "stages/register.h"
#include "trainer/data_parallel.h"

namespace ngdf {
namespace {

constexpr const char* kUsage = R"(ngdf - Neural Grasp Distance Fields toolkit

usage: ngdf <command> [options]

commands:
  run RECIPE        build the recipe's stages (skips what is fresh, resumes what is not)
  status RECIPE     per stage: fresh, incomplete, stale or missing; items done and failed
  clean RECIPE STAGE  delete a stage's outputs and those of every stage after it
  inspect FILE      a human summary of any file ngdf reads or writes (--png DIR for previews)
  levelset MODEL.. RECIPE  descend an exported field (or the mean of several) from held-out queries of the recipe's objects
                    and shake-test the results (the paper's Table I); see ngdf levelset --help
  plan RECIPE       plan Franka Panda reach-and-grasps with the exported field and check them in Bullet
                    (the paper's Table II); see ngdf plan --help
  perceive CAPTURE  segment a captured depth image or cloud, sample it, reconstruct its surface and SDF
                    (--out DIR); then ngdf plan --capture DIR --model FILE plans a grasp for it
  eval-encoder ENCODER  judge a pretrained shape encoder on an ACRONYM-layout folder (--objects-root DIR):
                    occupancy IoU, latent rank, equivariance per category; see ngdf eval-encoder --help
  stages            the stages this build knows and their options
  --version         print the version

common options:
  --workdir DIR     override the recipe's workdir
  --workdir-root DIR  every workdir, the recipe's and its upstream's, keeps its folder name under DIR
  --set KEY=VALUE   override any recipe key, e.g. --set stages.ingest.max_grasps=100
  --threads N       worker threads (0 = all cores)
  --log-level L     debug, info, warning, error or quiet (default info)
  -h, --help        help for a command

run options:
  --only S[,S...]   run just these stages (their upstream must be fresh)
  --from S          run stage S and every stage after it
  --force           redo every item of the selected stages
  --shard K/N       process every N-th item starting at K (K in 0..N-1); shard manifests merge
)";

struct Arguments {
  std::vector<std::string> positional;
  RecipeOverrides overrides;
  RunOptions run;
  InspectOptions inspect;
  std::vector<std::pair<std::string, std::string>> levelset;  // value, stages.levelset key
  std::vector<std::pair<std::string, std::string>> plan;      // value, stages.plan key
  CaptureArguments capture;                                   // perceive, plan --capture
  EncoderEvalArguments encoder_eval;                          // eval-encoder
  bool help = false;
};

// A flag's integer value, or an error naming the flag.
int IntValue(const std::string& flag, const std::string& v) {
  try {
    return std::stoi(v);
  } catch (...) {
    throw InputError(flag + " needs a number, got '" + v + "'");
  }
}

// --shard K/N.
void ParseShard(const std::string& v, RunOptions* run) {
  const auto parts = Split(v, '/');
  try {
    if (parts.size() != 2) throw 0;
    run->shard = std::stoi(parts[0]);
    run->shards = std::stoi(parts[1]);
  } catch (...) {
    throw InputError("--shard needs K/N, got '" + v + "'");
  }
}

Arguments Parse(int argc, char** argv, int first) {
  Arguments args;
  auto value = [&](int& i, const std::string& flag) -> std::string {
    if (i + 1 >= argc) throw InputError(flag + " needs a value");
    return argv[++i];
  };
  for (int i = first; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help")
      args.help = true;
    else if (arg == "--workdir")
      args.overrides.workdir = value(i, arg);
    else if (arg == "--workdir-root")
      args.overrides.workdir_root = value(i, arg);
    else if (arg == "--set")
      args.overrides.set.push_back(value(i, arg));
    else if (arg == "--threads") {
      args.overrides.threads = IntValue(arg, value(i, arg));
      if (args.overrides.threads < 0) throw InputError("--threads must be >= 0");
    } else if (arg == "--log-level")
      SetLogLevel(ParseLogLevel(value(i, arg)));
    else if (arg == "--only") {
      for (const auto& s : Split(value(i, arg), ',')) args.run.only.push_back(s);
    } else if (arg == "--from")
      args.run.from = value(i, arg);
    else if (arg == "--force")
      args.run.force = true;
    else if (arg == "--verify")
      args.run.verify = true;
    else if (arg == "--png")
      args.inspect.png_dir = value(i, arg);
    else if (arg == "--objects")
      args.levelset.emplace_back("[" + value(i, arg) + "]", "objects");
    else if (arg == "--samples")
      args.levelset.emplace_back(value(i, arg), "samples");
    else if (arg == "--steps")
      args.levelset.emplace_back(value(i, arg), "steps");
    else if (arg == "--seed") {
      args.levelset.emplace_back(value(i, arg), "seed");
      args.encoder_eval.seed = IntValue(arg, args.levelset.back().first);
    } else if (arg == "--objects-root")
      args.encoder_eval.objects_root = value(i, arg);
    else if (arg == "--categories")
      args.encoder_eval.categories = Split(value(i, arg), ',');
    else if (arg == "--clouds")
      args.encoder_eval.clouds = IntValue(arg, value(i, arg));
    else if (arg == "--points")
      args.encoder_eval.points = IntValue(arg, value(i, arg));
    else if (arg == "--camera-rig")
      args.encoder_eval.camera_rig = value(i, arg);
    else if (arg == "--views")
      args.encoder_eval.views = IntValue(arg, value(i, arg));
    else if (arg == "--canonical-turn")
      args.encoder_eval.canonical_turn = value(i, arg);
    else if (arg == "--mesh-pattern")
      args.encoder_eval.mesh_pattern = value(i, arg);
    else if (arg == "--trials")
      args.plan.emplace_back(value(i, arg), "trials");
    else if (arg == "--variants")
      args.plan.emplace_back("[" + value(i, arg) + "]", "variants");
    else if (arg == "--model") {
      args.capture.model.push_back(std::filesystem::absolute(value(i, arg)).string());
    } else if (arg == "--intrinsics")
      args.capture.intrinsics = value(i, arg);
    else if (arg == "--out" || arg == "--capture") {
      args.capture.out = value(i, arg);
      args.encoder_eval.out = args.capture.out;
    } else if (arg == "--reference-mesh")
      args.capture.reference_mesh = value(i, arg);
    else if (arg == "--registered-pose")
      args.capture.registered_pose = true;
    else if (arg == "--no-physics")
      args.levelset.emplace_back("false", "physics");
    else if (arg == "--export")
      args.inspect.export_path = value(i, arg);
    else if (arg == "--sample")
      args.inspect.sample = IntValue(arg, value(i, arg));
    else if (arg == "--shard")
      ParseShard(value(i, arg), &args.run);
    else if (!arg.empty() && arg[0] == '-') {
      throw InputError("unknown option '" + arg + "'; see ngdf --help");
    } else {
      args.positional.push_back(arg);
    }
  }
  return args;
}

const StageRegistry& Registry() { return BuiltinStages(); }

// The signal that asked for the cancellation (SIGINT when none did): a cancelled command exits
// with 128 + its number, as a shell reports a process ended by it (130 for Ctrl-C, 143 for
// SIGTERM, which Slurm and timeout send).
volatile std::sig_atomic_t g_cancel_signal = SIGINT;

void OnSignal(int signal) {
  g_cancel_signal = signal;
  GlobalCancellation().RequestCancel();
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process at once
}

// 0 when every item succeeded; otherwise names each failure and returns 1.
int ReportFailures(const RunSummary& summary) {
  if (summary.ok()) return 0;
  LOG_ERROR(summary.failed_items() << " items failed (the next run retries only these):");
  for (const auto& stage : summary.stages)
    for (const auto& [id, error] : stage.failures) LOG_ERROR("  " << stage.stage << "/" << id << ": " << error);
  return 1;
}

int CommandRun(const Arguments& args) {
  if (args.help || args.positional.size() != 1) {
    std::cout << "usage: ngdf run RECIPE [--workdir D] [--only S[,S...]] [--from S] [--force] [--threads N]\n"
                 "                [--shard K/N] [--set k=v] [--verify]\n"
                 "  --verify  re-hash done items' outputs against their manifests and redo those that changed\n";
    return args.help ? 0 : 2;
  }
  const Recipe recipe = LoadRecipe(args.positional[0], args.overrides);
  Pipeline pipeline(recipe, Registry());
  LOG_INFO("ngdf " << VersionString() << ": recipe " << recipe.file.string() << ", workdir " << recipe.workdir.string()
                   << ", " << ResolveThreadCount(recipe.threads) << " threads");
  return ReportFailures(pipeline.Run(args.run));
}

int CommandStatus(const Arguments& args) {
  if (args.help || args.positional.size() != 1) {
    std::cout << "usage: ngdf status RECIPE [--workdir D] [--set k=v] [--verify]\n"
                 "  --verify  re-hash every done item's outputs against the manifest\n";
    return args.help ? 0 : 2;
  }
  const Recipe recipe = LoadRecipe(args.positional[0], args.overrides);
  Pipeline pipeline(recipe, Registry());
  std::cout << "recipe  " << recipe.file.string() << "\nworkdir " << recipe.workdir.string() << "\n";
  if (!recipe.upstream.empty())
    std::cout << "upstream " << recipe.upstream.string() << " (workdir " << recipe.paths.upstream_workdir.string()
              << ")\n";
  bool all_fresh = true;
  for (const auto& status : pipeline.Status(args.run.verify)) {
    char line[256];
    std::snprintf(line, sizeof(line), "  %-14s %-10s %5d done %5d failed of %5d  [%s]", status.stage.c_str(),
                  ToString(status.state), status.items_done, status.items_failed, status.items_total,
                  status.fingerprint.c_str());
    std::cout << line;
    if (!status.reason.empty() && status.state != StageState::kFresh) std::cout << "  " << status.reason;
    std::cout << "\n";
    all_fresh = all_fresh && status.state == StageState::kFresh;
  }
  return all_fresh ? 0 : 3;
}

int CommandClean(const Arguments& args) {
  if (args.help || args.positional.size() != 2) {
    std::cout << "usage: ngdf clean RECIPE STAGE [--workdir D]\n";
    return args.help ? 0 : 2;
  }
  const Recipe recipe = LoadRecipe(args.positional[0], args.overrides);
  Pipeline pipeline(recipe, Registry());
  for (const auto& stage : pipeline.Clean(args.positional[1]))
    std::cout << "removed " << (recipe.workdir / stage).string() << "\n";
  return 0;
}

int CommandInspect(const Arguments& args) {
  if (args.help || args.positional.empty()) {
    std::cout << "usage: ngdf inspect FILE [FILE...] [--png DIR] [--sample K] [--export CLOUD.pcd|.ply]\n"
                 "  --png DIR      write PNG previews (clouds: the sample's depth images and cloud)\n"
                 "  --sample K     which cloud of a clouds file (default 0)\n"
                 "  --export FILE  write that cloud (network frame) as PCD or PLY\n";
    return args.help ? 0 : 2;
  }
  for (const auto& file : args.positional) InspectFile(file, std::cout, args.inspect);
  return 0;
}

int CommandLevelSet(Arguments args) {
  if (args.help || args.positional.size() < 2) {
    std::cout << "usage: ngdf levelset MODEL [MODEL...] RECIPE [--objects A,B] [--samples N] [--steps N] [--seed S]\n"
                 "                     [--no-physics] [--workdir D] [--threads N] [--set stages.levelset.KEY=V]\n"
                 "  MODEL   an exported field (export/ngdf_model.h5 of any workdir); several fields\n"
                 "          (trained on the same data and encoder) are descended as their mean\n"
                 "  RECIPE  the recipe whose objects, queries, clouds and relabel options to use; its\n"
                 "          queries (and render, for cloud-frame models) must be done. Writes\n"
                 "          <workdir>/levelset/{table.md,table.csv,levelset.h5,paths_<object>.png}.\n";
    return args.help ? 0 : 2;
  }
  std::vector<std::string> models;
  for (size_t i = 0; i + 1 < args.positional.size(); ++i) {
    const std::filesystem::path model = std::filesystem::absolute(args.positional[i]);
    if (!std::filesystem::exists(model)) throw InputError(model.string() + ": no such model file");
    models.push_back(model.string());
  }
  args.overrides.set.insert(args.overrides.set.begin(), "stages.levelset.model=" + nlohmann::json(models).dump());
  for (const auto& [flag, key] : args.levelset) args.overrides.set.push_back("stages.levelset." + key + "=" + flag);
  const Recipe recipe = LoadRecipe(args.positional.back(), args.overrides);
  Pipeline pipeline(recipe, Registry());
  RunOptions run;
  run.only = {"levelset"};
  run.force = true;
  if (const int failed = ReportFailures(pipeline.Run(run))) return failed;
  std::cout << ReadFileToString(recipe.workdir / "levelset" / "table.md");
  return 0;
}

int CommandEvalEncoder(Arguments args) {
  if (args.help || args.positional.size() != 1) {
    std::cout << "usage: ngdf eval-encoder ENCODER --objects-root DIR [--categories A,B] [--clouds N] [--points N]\n"
                 "                         [--camera-rig uniform|fixed] [--views N] [--canonical-turn MODE]\n"
                 "                         [--mesh-pattern GLOB] [--workdir D] [--out CSV] [--seed S] [--threads N]\n"
                 "  ENCODER  a pretrained encoder (pretrain/encoder.h5, or one of its checkpoints)\n"
                 "  Renders --clouds clouds (default 8) of every object of DIR (the ACRONYM layout: grasps/ and\n"
                 "  meshes/), labels --points occupancy points each (default 20000), in a resumable workspace\n"
                 "  (--workdir, default eval_encoder/; its recipe is written beside it), and prints per category\n"
                 "  the decoder's occupancy IoU at logit 0 and at the best threshold, the latent's eigenvalue\n"
                 "  fractions and lean toward world z, and the equivariance error. --views 1 renders single-view\n"
                 "  clouds (the first camera of the rig). --canonical-turn: the ingest stage's turn about z that the\n"
                 "  encoder's recipe used (its frame head's x target; pretrain/encoder.yaml: farthest_along_x).\n"
                 "  --mesh-pattern reads DIR as a folder of meshes instead (the glob below DIR, metres; the id is\n"
                 "  the parent folder's name when the glob has a '/', e.g. */textured.obj for the YCB layout).\n"
                 "  --out writes a row per object, with the encoder's split (train, held_out, unseen).\n";
    return args.help ? 0 : 2;
  }
  args.encoder_eval.encoder = args.positional[0];
  if (!args.overrides.workdir.empty()) args.encoder_eval.workdir = args.overrides.workdir;
  if (args.overrides.threads >= 0) args.encoder_eval.threads = args.overrides.threads;
  return RunEvalEncoder(args.encoder_eval);
}

int CommandPerceive(Arguments args) {
  if (args.help || args.positional.size() != 1) {
    std::cout << "usage: ngdf perceive DEPTH_OR_CLOUD [--intrinsics CAMERA.json] --out DIR [--reference-mesh MESH]\n"
                 "                     [--set KEY=VALUE]\n"
                 "  Segments the object of a capture (a depth image .npy/.png with its camera file, or a camera-\n"
                 "  frame cloud .pcd/.ply), samples it for the encoder, places it in the robot's base frame and\n"
                 "  reconstructs its surface. Writes DIR/{object.pcd,cloud.h5,surface.obj,sdf.h5,perceive.json}\n"
                 "  and, for depth images, perceive.png. --reference-mesh registers the object's true mesh to the\n"
                 "  cloud (ICP; DIR/reference.obj) and measures the surface against it. Keys: ngdf stages lists\n"
                 "  none of them; see docs/stages.md, section perceive.\n";
    return args.help ? 0 : 2;
  }
  args.capture.input = args.positional[0];
  args.capture.set = args.overrides.set;
  return RunPerceive(args.capture);
}

int CommandPlan(Arguments args) {
  if (!args.capture.out.empty() && !args.help) {
    args.capture.set = args.overrides.set;
    return RunPlanCapture(args.capture);
  }
  if (args.help || args.positional.size() != 1) {
    std::cout << "usage: ngdf plan RECIPE [--model FILE] [--trials N] [--variants V,V] [--objects A,B] [--seed S]\n"
                 "                 [--workdir D] [--threads N] [--set stages.plan.KEY=V]\n"
                 "       ngdf plan --capture DIR --model FILE [--registered-pose] [--set stages.plan.KEY=V]\n"
                 "  With --capture: one reach-and-grasp for the object ngdf perceive wrote to DIR, checked in\n"
                 "  Bullet on DIR/reference.obj (or the reconstructed DIR/surface.obj, a proxy); writes\n"
                 "  DIR/plan.json and DIR/reach.png; exit 0 when the check succeeds, 3 when it fails.\n"
                 "  --registered-pose: for a field in the object's axes, the object's pose from the mesh\n"
                 "  that ngdf perceive --reference-mesh registered to the cloud (DIR/perceive.json).\n"
                 "  Plans Franka Panda reach-and-grasps for the recipe's objects (Table II) with the\n"
                 "  workdir's exported field (or --model), checks each in Bullet and writes\n"
                 "  <workdir>/plan/{table.md,table.csv,timing.md,timing.csv,plan.h5,reach_*.png}.\n"
                 "  Variants: "
              << Join(GraspPlannerNames(), ", ") << ".\n";
    return args.help ? 0 : 2;
  }
  for (const auto& [flag, key] : args.plan) args.overrides.set.push_back("stages.plan." + key + "=" + flag);
  // --model repeats: the fields averaged, as the capture form takes them.
  if (!args.capture.model.empty())
    args.overrides.set.push_back("stages.plan.model=" + nlohmann::json(args.capture.model).dump());
  for (const auto& [flag, key] : args.levelset)
    if (key == "seed" || key == "objects") args.overrides.set.push_back("stages.plan." + key + "=" + flag);
  const Recipe recipe = LoadRecipe(args.positional.back(), args.overrides);
  Pipeline pipeline(recipe, Registry());
  RunOptions run;
  run.only = {"plan"};
  run.force = true;
  if (const int failed = ReportFailures(pipeline.Run(run))) return failed;
  std::cout << ReadFileToString(recipe.workdir / "plan" / "table.md")
            << ReadFileToString(recipe.workdir / "plan" / "timing.md");
  return 0;
}

int CommandStages() {
  for (const auto& name : Registry().Names()) {
    auto stage = Registry().Create(name);
    std::cout << name << ": " << stage->description();
    if (!stage->dependencies().empty()) std::cout << " (after " << Join(stage->dependencies(), ", ") << ")";
    std::cout << "\n";
    const nlohmann::json defaults = stage->ResolvedOptions();
    for (const auto& [key, doc] : stage->OptionDocs())
      std::cout << "  " << key << " = " << defaults[key].dump() << "  # " << doc << "\n";
  }
  return 0;
}

int Main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--version" || command == "version") {
    std::cout << "ngdf " << VersionString() << "\n";
    std::cout << "MPI data-parallel training: "
              << (BuiltWithMpi() ? MpiLibraryVersion() : "unavailable (built without MPI)") << "\n";
    return 0;
  }
  if (command == "-h" || command == "--help" || command == "help") {
    std::cout << kUsage;
    return 0;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const Arguments args = Parse(argc, argv, 2);
  // The command table: one entry per command, the nearest name for a typo.
  struct Command {
    const char* name;
    int (*run)(const Arguments&);
  };
  static const Command kCommands[] = {
      {"run", CommandRun},
      {"status", CommandStatus},
      {"clean", CommandClean},
      {"inspect", CommandInspect},
      {"levelset", [](const Arguments& a) { return CommandLevelSet(a); }},
      {"plan", [](const Arguments& a) { return CommandPlan(a); }},
      {"perceive", [](const Arguments& a) { return CommandPerceive(a); }},
      {"stages", [](const Arguments&) { return CommandStages(); }},
      {"eval-encoder", [](const Arguments& a) { return CommandEvalEncoder(a); }},
  };
  std::vector<std::string> names;
  for (const Command& entry : kCommands) {
    if (command == entry.name) return entry.run(args);
    names.emplace_back(entry.name);
  }
  throw InputError("unknown command '" + command + "'; did you mean '" + NearestWord(command, names) +
                   "'? (ngdf --help)");
}

}  // namespace
}  // namespace ngdf

namespace {

// Rank 0 runs the command; the ranks above it serve its data-parallel jobs until it is done.
int RunOnThisRank(int argc, char** argv) {
  ngdf::Communicator& world = ngdf::World();
  if (world.rank() != 0) {
    try {
      ngdf::ServeDataParallelJobs(world);
      return 0;
    } catch (const std::exception& e) {
      ngdf::LogMessage(ngdf::LogLevel::kError, "MPI rank " + std::to_string(world.rank()) + ": " + e.what());
      world.Abort(1);
    }
  }
  int code = 1;
  try {
    code = ngdf::Main(argc, argv);
  } catch (const ngdf::Cancelled&) {
    ngdf::LogMessage(ngdf::LogLevel::kError, "interrupted; finished items are kept, run again to resume");
    code = 128 + int(ngdf::g_cancel_signal);
  } catch (const ngdf::InputError& e) {
    ngdf::LogMessage(ngdf::LogLevel::kError, e.what());
    code = 2;
  } catch (const std::exception& e) {
    ngdf::LogMessage(ngdf::LogLevel::kError, e.what());
    code = 1;
  }
  ngdf::EndDataParallelJobs(world);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  ngdf::KeepLargeAllocationsOnTheHeap();
  try {
    ngdf::StartWorld(&argc, &argv);
  } catch (const ngdf::InputError& e) {
    ngdf::LogMessage(ngdf::LogLevel::kError, e.what());
    return 2;
  }
  const int code = RunOnThisRank(argc, argv);
  ngdf::StopWorld();
  if (ngdf::Hdf5HasUnclosableFiles()) {
    // HDF5's exit cleanup would crash on the file it could not close (io/hdf5_file.h).
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    std::_Exit(code);
  }
  return code;
}
