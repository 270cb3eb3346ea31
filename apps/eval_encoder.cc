#include "apps/eval_encoder.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "core/thread_pool.h"
#include "io/clouds_file.h"
#include "io/hdf5_file.h"
#include "io/occupancy_file.h"
#include "pipeline/manifest.h"
#include "pipeline/runner.h"
#include "stages/register.h"
#include "trainer/encoder_eval.h"

namespace ngdf {

namespace fs = std::filesystem;

namespace {

// The recipe of the renders and labels: the encoder's own training conditions by default (the
// turned camera rig, 1,500 points a cloud, NDF's jittered grid), no scale augmentation.
std::string EvalRecipe(const EncoderEvalArguments& args, const fs::path& workdir) {
  std::string categories;
  for (const auto& category : args.categories) categories += (categories.empty() ? "" : ", ") + category;
  std::ostringstream recipe;
  recipe << "# written by ngdf eval-encoder for " << fs::absolute(args.encoder).string() << "\n"
         << "name: eval_encoder\nworkdir: " << workdir.string() << "\nseed: " << args.seed
         << "\nthreads: " << args.threads << "\nobjects:\n  root: " << fs::absolute(args.objects_root).string() << "\n";
  if (args.mesh_pattern.empty()) {
    recipe << "  source: acronym\n";
    if (!categories.empty()) recipe << "  categories: [" << categories << "]\n";
  } else {
    recipe << "  source: meshes\n  pattern: \"" << args.mesh_pattern
           << "\"\n  id_from: " << (args.mesh_pattern.find('/') == std::string::npos ? "stem" : "folder") << "\n";
  }
  // The first `views` of the render stage's four yaws (45, 135, 225, 315 deg).
  std::string yaws;
  for (int64_t v = 0; v < args.views; ++v) yaws += (v ? ", " : "") + std::to_string(45 + 90 * v);
  recipe << "stages:\n  ingest: {require_watertight: false, canonical_turn: " << args.canonical_turn
         << "}\n  render: {clouds_per_object: " << args.clouds << ", points: 1500, camera_rig: " << args.camera_rig
         << ", camera_yaws_deg: [" << yaws << "]}\n  occupancy: {points: " << args.points
         << ", sampling: jittered_grid}\n";
  return recipe.str();
}

}  // namespace

int RunEvalEncoder(const EncoderEvalArguments& args) {
  NGDF_CHECK_INPUT(!args.encoder.empty(), "ngdf eval-encoder: give the encoder file (pretrain/encoder.h5)");
  NGDF_CHECK_INPUT(!args.objects_root.empty(), "ngdf eval-encoder: --objects-root DIR is required");
  NGDF_CHECK_INPUT(fs::is_directory(args.objects_root),
                   "--objects-root " << args.objects_root << " is not a folder (expected the ACRONYM layout)");
  NGDF_CHECK_INPUT(!args.mesh_pattern.empty() || fs::is_directory(fs::path(args.objects_root) / "grasps"),
                   "--objects-root " << args.objects_root
                                     << " has no grasps/ folder (the ACRONYM layout); for a folder of meshes give "
                                        "--mesh-pattern GLOB, e.g. */textured.obj");
  NGDF_CHECK_INPUT(args.mesh_pattern.find_first_of("\"\n") == std::string::npos,
                   "--mesh-pattern must not hold a quote or a line break, got " << args.mesh_pattern);
  NGDF_CHECK_INPUT(args.mesh_pattern.empty() || args.categories.empty(),
                   "--categories selects ACRONYM categories; with --mesh-pattern give a narrower glob instead");
  NGDF_CHECK_INPUT(args.clouds >= 1 && args.clouds <= 10000, "--clouds must be in [1, 10000], got " << args.clouds);
  NGDF_CHECK_INPUT(args.views >= 1 && args.views <= 4, "--views must be in [1, 4], got " << args.views);
  NGDF_CHECK_INPUT(args.points >= 1 && args.points <= 10'000'000,
                   "--points must be in [1, 10000000], got " << args.points);
  const EncoderFile encoder = ReadUntrustedHdf5(args.encoder, [&] { return ReadEncoderFile(args.encoder, false); });
  const fs::path workdir = fs::absolute(args.workdir).lexically_normal();
  const fs::path recipe_path = workdir.string() + ".yaml";
  WriteFileAtomic(recipe_path, EvalRecipe(args, workdir));
  StageRegistry registry;
  RegisterBuiltinStages(registry);
  Pipeline pipeline(LoadRecipe(recipe_path), registry);
  const RunSummary summary = pipeline.Run(RunOptions{});
  std::vector<PretrainObject> objects;
  const Manifest rendered = ReadManifest(workdir / "render" / "manifest.json");
  for (const auto& [id, record] : ReadManifest(workdir / "occupancy" / "manifest.json").items) {
    const auto render = rendered.items.find(id);
    if (record.status != ItemStatus::kDone || render == rendered.items.end() ||
        render->second.status != ItemStatus::kDone)
      continue;
    PretrainObject object;
    object.id = id;
    object.occupancy = ReadOccupancyFile(workdir / "occupancy" / (id + ".h5"));
    object.clouds = ReadCloudsFile(workdir / "render" / (id + ".h5")).samples;
    objects.push_back(std::move(object));
  }
  const EncoderEvaluation evaluation =
      EvaluateEncoder(encoder, objects, 0, uint64_t(args.seed), ResolveThreadCount(args.threads));
  std::cout << "encoder " << args.encoder << " (step " << encoder.state.step << " of " << encoder.total_steps << "), "
            << objects.size() << " objects of " << args.objects_root << ", " << args.clouds
            << " clouds each (camera rig " << args.camera_rig << ", " << args.views << " view"
            << (args.views > 1 ? "s" : "") << ")\n\n"
            << evaluation.Table();
  int unseen = 0, held_out = 0, train = 0;
  for (const auto& row : evaluation.objects)
    (row.split == "train" ? train : row.split == "held_out" ? held_out : unseen) += 1;
  std::cout << "\nobjects by the encoder's split: " << train << " trained on, " << held_out << " held out, " << unseen
            << " never seen\n";
  if (!args.out.empty()) {
    WriteFileAtomic(args.out, evaluation.ObjectsCsv());
    std::cout << "per-object rows: " << args.out << "\n";
  }
  return summary.ok() ? 0 : 1;
}

}  // namespace ngdf
