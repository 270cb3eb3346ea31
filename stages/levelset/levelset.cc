#include "stages/levelset/levelset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/random.h"
#include "core/strings.h"
#include "core/thread_pool.h"
#include "field/network_frame.h"
#include "geometry/gripper.h"
#include "geometry/nearest_grasp.h"
#include "io/clouds_file.h"
#include "io/hdf5_file.h"
#include "io/object_file.h"
#include "io/queries_file.h"
#include "physics/shake.h"
#include "pipeline/recipe.h"
#include "planner/observation.h"
#include "stages/checkpoint_folder.h"
#include "stages/export/export.h"
#include "stages/relabel/relabel.h"
#include "viz/pose_paths.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

// One start of one object, and what became of it.
struct Sample {
  int object = 0;
  int64_t query_row = 0;
  int cloud = -1;  // -1 in the object frame
  Eigen::Isometry3d object_from_network = Eigen::Isometry3d::Identity();
  LevelSetSummary path;
  Eigen::Isometry3d object_from_wrist_start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d object_from_wrist = Eigen::Isometry3d::Identity();
  double train_set_error = 0;  // min over training positives of the mean control-point L1 (m)
  int nearest_positive = -1;
  double tip_to_cloud = -1;  // m from the final tool centre point to the nearest cloud point (-1: no cloud)
  ShakeResult shake;
  bool tested = false;
};

struct ObjectData {
  std::string id;
  bool trained_on = false;  // one of the field's training objects (else an object it never saw)
  ObjectRecord object;
  QueriesRecord queries;
  std::vector<CloudSample> clouds;
  int64_t first_held_out = 0;                    // the first cloud a sample may draw
  std::unique_ptr<NearestGraspIndex> positives;  // the training labels' metric, half turn as labelled
};

struct Stats {
  double mean = 0, std = 0;
};
Stats MeanStd(const std::vector<double>& values) {
  Stats s;
  if (values.empty()) return s;
  for (double v : values) s.mean += v;
  s.mean /= double(values.size());
  for (double v : values) s.std += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(s.std / double(values.size()));  // population std, as numpy's default
  return s;
}

// An object's ingested mesh, labelled queries and (in the cloud frame) its rendered clouds.
ObjectData LoadObject(const StageContext& context, const std::string& id, const GraspFieldInfo& info) {
  ObjectData data;
  data.id = id;
  data.trained_on = std::find(info.objects.begin(), info.objects.end(), id) != info.objects.end();
  data.object = ReadObjectFile(context.UpstreamItemPath("ingest", id));
  data.queries = ReadQueriesFile(context.UpstreamItemPath("queries", id));
  NGDF_CHECK_INPUT(!data.queries.positives.empty(), id << ": the queries stage has no positives to compare with");
  data.positives = std::make_unique<NearestGraspIndex>(data.queries.positives, data.queries.symmetric);
  if (info.frame != PoseFrame::kCloud) return data;
  const fs::path clouds_path = context.UpstreamItemPath("render", id);
  NGDF_CHECK_INPUT(fs::exists(clouds_path), "the model works in the cloud frame, but "
                                                << clouds_path.string() << " (the render stage's clouds of " << id
                                                << ") is missing");
  CloudsRecord rendered = ReadCloudsFile(clouds_path);
  CheckUnscaledClouds(rendered, clouds_path);
  data.clouds = std::move(rendered.samples);
  const int64_t clouds = static_cast<int64_t>(data.clouds.size());
  data.first_held_out = CloudSplit{info.held_out_clouds}.FirstEvaluationCloud(clouds);
  if (data.first_held_out == 0)
    LOG_WARNING("levelset: " << id << ": the model held out none of its " << clouds
                             << " clouds; the evaluation uses training clouds");
  return data;
}

// `count` starts for object `o`: held-out query rows (never a training row) of the uniform draw,
// in a seeded order (rows drawn near a positive would start the descent next to its answer), each
// with a held-out cloud in the cloud frame.
void DrawSamples(const ObjectData& data, int o, int64_t count, uint64_t seed, std::vector<Sample>& samples) {
  if (data.queries.near_rows < 0)
    LOG_WARNING("levelset: " << data.id
                             << ": the queries file predates near_rows; if it was made with "
                                "near_fraction > 0, some starts lie near a positive (rerun the queries stage)");
  std::vector<int64_t> candidates;
  for (int64_t r = std::max<int64_t>(0, data.queries.near_rows); r < data.queries.rows(); ++r)
    if (data.queries.validation[size_t(r)] && !data.queries.is_positive[size_t(r)]) candidates.push_back(r);
  NGDF_CHECK_INPUT(!candidates.empty(), data.id << ": no held-out query rows to start from");
  Random random(MixSeed(seed, HashBytes(data.id)));
  const std::vector<int64_t> order = ShuffledIndices(candidates.size(), random);
  const int64_t clouds = static_cast<int64_t>(data.clouds.size());
  for (int64_t s = 0; s < count; ++s) {
    Sample sample;
    sample.object = o;
    sample.query_row = candidates[size_t(order[size_t(s % int64_t(order.size()))])];
    if (clouds > 0)
      sample.cloud =
          static_cast<int>(data.first_held_out + int64_t(random.UniformInt(uint64_t(clouds - data.first_held_out))));
    samples.push_back(sample);
  }
}

// Descends one sample's start to the level set and measures the result against the training
// positives (and, with a tester, the relabel stage's shake test).
void RunSample(Sample& sample, const ObjectData& data, const GraspField& field, GraspFieldEvaluator& evaluator,
               const LevelSetOptions& descent, ShakeTester* tester, const CancellationToken* cancel) {
  const CloudObservation seen = ObserveCloud(field, sample.cloud >= 0 ? &data.clouds[size_t(sample.cloud)] : nullptr);
  const Eigen::Isometry3d tip_from_wrist = Translation(Eigen::Vector3d(0, 0, -field.info().tip_offset_m));
  evaluator.SetLatent(seen.latent.data());
  sample.object_from_wrist_start = data.queries.Pose(sample.query_row);
  const Eigen::Isometry3d network_from_tip =
      seen.network_from_object * sample.object_from_wrist_start * tip_from_wrist.inverse();
  const bool cloud_frame = sample.cloud >= 0;
  sample.path =
      DescendToLevelSet(evaluator, field, network_from_tip, descent, cloud_frame ? &seen.points : nullptr, cancel);
  if (sample.path.status == SolverStatus::kCancelled) throw Cancelled();
  for (const Eigen::Vector3d& point : seen.points) {
    const double d = (point - sample.path.final.translation()).norm();
    if (sample.tip_to_cloud < 0 || d < sample.tip_to_cloud) sample.tip_to_cloud = d;
  }
  sample.object_from_network = seen.network_from_object.inverse();
  sample.object_from_wrist = sample.object_from_network * sample.path.final * tip_from_wrist;
  const NearestGrasp nearest = data.positives->Find(sample.object_from_wrist);
  sample.train_set_error = nearest.mean();
  sample.nearest_positive = nearest.index;
  if (tester) {
    // Gravity is off in the test, so the object's own frame is where the cloud saw it, up to a
    // rigid motion of the whole scene.
    sample.shake = tester->Test(sample.object_from_wrist);
    sample.tested = true;
  }
}

// One object's samples as columns, and its row of the tables.
struct ObjectResult {
  std::vector<double> start_predicted, predicted, errors, starts, finals, tip_to_cloud;
  std::vector<int64_t> rows, clouds, nearest, in_hand;
  std::vector<int8_t> phases;
  int successes = 0, tested = 0;
  int failures[6] = {0, 0, 0, 0, 0, 0};  // by ShakePhase
  std::vector<PosePath> plotted;
};

ObjectResult CollectObject(const std::vector<Sample>& samples, int o, int64_t plotted_paths,
                           const Eigen::Isometry3d& tip_from_wrist) {
  ObjectResult r;
  for (const Sample& s : samples) {
    if (s.object != o) continue;
    r.start_predicted.push_back(s.path.start_distance);
    r.predicted.push_back(s.path.final_distance);
    r.errors.push_back(s.train_set_error);
    r.rows.push_back(s.query_row);
    r.clouds.push_back(s.cloud);
    r.nearest.push_back(s.nearest_positive);
    r.in_hand.push_back(s.path.final_points_in_hand);
    r.tip_to_cloud.push_back(s.tip_to_cloud);
    r.phases.push_back(static_cast<int8_t>(s.tested ? int(s.shake.phase) : -1));
    r.starts.resize(r.starts.size() + 16);
    IsometryToRowMajor(s.object_from_wrist_start, &r.starts[r.starts.size() - 16]);
    r.finals.resize(r.finals.size() + 16);
    IsometryToRowMajor(s.object_from_wrist, &r.finals[r.finals.size() - 16]);
    r.tested += s.tested;
    r.successes += s.tested && s.shake.success();
    if (s.tested) ++r.failures[int(s.shake.phase)];
    if (int64_t(r.plotted.size()) < plotted_paths) {
      PosePath p;
      for (const auto& tip : s.path.path) p.object_from_wrist.push_back(s.object_from_network * tip * tip_from_wrist);
      p.success = s.tested && s.shake.success();
      r.plotted.push_back(std::move(p));
    }
  }
  return r;
}

void WriteObjectGroup(H5File& file, const std::string& id, bool trained_on, const ObjectResult& r) {
  const size_t n = r.predicted.size();
  const std::string object = "objects/" + id, group = object + "/";
  file.Write<int64_t>(group + "query_row", r.rows, {n});
  file.Write<int64_t>(group + "cloud", r.clouds, {n});
  file.Write<double>(group + "start_predicted_m", r.start_predicted, {n});
  file.Write<double>(group + "final_predicted_m", r.predicted, {n});
  file.Write<double>(group + "train_set_error_m", r.errors, {n});
  file.Write<int64_t>(group + "nearest_positive", r.nearest, {n});
  file.Write<int64_t>(group + "cloud_points_in_hand", r.in_hand, {n});
  file.Write<double>(group + "tip_to_cloud_m", r.tip_to_cloud, {n});
  file.Write<int8_t>(group + "shake_phase", r.phases, {n});
  file.Write<double>(group + "object_from_wrist_start", r.starts, {n, 4, 4});
  file.Write<double>(group + "object_from_wrist", r.finals, {n, 4, 4});
  file.SetAttribute(object, "trained_on", int64_t{trained_on});
}

// Appends the object's rows to table.md and table.csv; returns its manifest summary.
nlohmann::json TableRows(const std::string& id, bool trained_on, const ObjectResult& r, std::ostringstream& md,
                         std::ostringstream& csv) {
  const size_t n = r.predicted.size();
  const Stats error = MeanStd(r.errors), start = MeanStd(r.start_predicted), final_distance = MeanStd(r.predicted);
  const double success = r.tested > 0 ? double(r.successes) / double(r.tested) : -1;
  char line[512];
  const std::string failure_counts = r.tested > 0
                                         ? std::to_string(r.failures[1]) + " / " + std::to_string(r.failures[2]) +
                                               " / " + std::to_string(r.failures[3]) + " / " +
                                               std::to_string(r.failures[4]) + " / " + std::to_string(r.failures[5])
                                         : "";
  std::snprintf(line, sizeof(line), "| %s | %s | %zu | %.4f -> %.4f | %.4f +- %.4f | %s | %s |\n", id.c_str(),
                trained_on ? "yes" : "no", n, start.mean, final_distance.mean, error.mean, error.std,
                r.tested > 0 ? (std::to_string(r.successes) + "/" + std::to_string(r.tested) + " = " +
                                std::to_string(success).substr(0, 5))
                                   .c_str()
                             : "not tested",
                failure_counts.c_str());
  md << line;
  csv << id << ',' << n << ',' << start.mean << ',' << final_distance.mean << ',' << error.mean << ',' << error.std
      << ',' << success;
  for (int phase = 1; phase <= 5; ++phase) csv << ',' << (r.tested > 0 ? r.failures[phase] : -1);
  csv << ',' << int(trained_on) << '\n';
  return {{"trained_on", trained_on},
          {"train_set_error_mean_m", error.mean},
          {"train_set_error_std_m", error.std},
          {"final_predicted_m", final_distance.mean},
          {"grasp_success", success}};
}

// levelset.h5, table.md, table.csv and the path pictures; returns the manifest summary.
nlohmann::json WriteResults(const StageContext& context, const LevelSetStageOptions& options,
                            const std::vector<fs::path>& members, const GraspFieldInfo& info,
                            const std::vector<ObjectData>& objects, const std::vector<Sample>& samples) {
  std::ostringstream md, csv;
  md << "| object | trained on | samples | predicted distance (m) | train-set error (m), mean +- std | grasp success | "
        "failures: collision / closing / linear / rotational / linear2 |\n"
     << "|---|---|---|---|---|---|---|\n";
  csv << "object,samples,start_predicted_m,final_predicted_m,train_set_error_mean_m,train_set_error_std_m,"
         "grasp_success,collision,closing,linear,rotational,linear2,trained_on\n";
  const Eigen::Isometry3d tip_from_wrist = Translation(Eigen::Vector3d(0, 0, -info.tip_offset_m));
  nlohmann::json summary = nlohmann::json::object();
  int unseen_successes = 0, unseen_tested = 0, unseen_objects = 0;
  CommitFileAtomic(context.stage_dir / "levelset.h5", [&](const fs::path& temporary) {
    H5File file = CreateSchemaFile(temporary, "ngdf.levelset", 1);
    file.SetAttribute("", "model", members.front().string());
    std::string member_list;
    for (const fs::path& member : members) member_list += member.string() + "\n";
    file.SetAttribute("", "members", member_list);
    if (options.model.size() > 1)
      file.SetAttribute(
          "", "ensemble",
          Join(PathStrings(std::vector<PathOption>(options.model.begin() + 1, options.model.end())), "\n"));
    file.SetAttribute("", "frame", std::string(EnumName(info.frame)));
    file.SetAttribute("", "steps", options.descent.steps);
    file.SetAttribute("", "clearance_weight", options.descent.clearance_weight);
    file.SetAttribute("", "clearance_margin_m", options.descent.clearance_margin_m);
    file.SetAttribute("", "clearance_steps", options.descent.clearance_steps);
    for (size_t o = 0; o < objects.size(); ++o) {
      const ObjectResult result = CollectObject(samples, static_cast<int>(o), options.plotted_paths, tip_from_wrist);
      const std::string& id = objects[o].id;
      WriteObjectGroup(file, id, objects[o].trained_on, result);
      summary[id] = TableRows(id, objects[o].trained_on, result, md, csv);
      if (!objects[o].trained_on && result.tested > 0) {
        unseen_successes += result.successes;
        unseen_tested += result.tested;
        ++unseen_objects;
      }
      WritePosePathsPng(context.stage_dir / ("paths_" + id + ".png"), id + ": level-set descent paths",
                        objects[o].object.mesh, result.plotted);
    }
  });
  if (unseen_tested > 0) {
    // Objects the field never trained on (a category field's held-out shapes), pooled.
    const double rate = double(unseen_successes) / double(unseen_tested);
    md << "\nObjects the field never trained on: " << unseen_objects << ", grasp success " << unseen_successes << "/"
       << unseen_tested << " = " << std::to_string(rate).substr(0, 5) << " (pooled over their descents).\n";
    summary["unseen_objects"] = {{"objects", unseen_objects},
                                 {"successes", unseen_successes},
                                 {"tested", unseen_tested},
                                 {"grasp_success", rate}};
  }
  WriteFileAtomic(context.stage_dir / "table.csv", csv.str());
  WriteFileAtomic(context.stage_dir / "table.md", md.str());
  LOG_INFO("levelset (" << options.descent.steps << " Adam steps from held-out queries"
                        << (info.frame == PoseFrame::kCloud ? ", held-out clouds" : "") << "):\n"
                        << md.str());
  return summary;
}

}  // namespace

std::string LevelSetStageOptions::Check() const {
  if (samples < 1) return "samples must be >= 1, got " + std::to_string(samples);
  if (plotted_paths < 0) return "plotted_paths must be >= 0, got " + std::to_string(plotted_paths);
  return descent.Check();
}

std::vector<StageItem> LevelSetStage::ListItems(const StageContext& context) {
  for (const PathOption& given : options_.model)
    NGDF_CHECK_INPUT(fs::exists(given.path), "stages.levelset.model: " << given.path << " does not exist");
  const std::vector<fs::path> members = FieldPaths(context, options_.model);
  const fs::path& model = members.front();
  if (!fs::exists(model)) return {};
  const std::vector<std::string> requested = options_.objects.empty() ? ReadModelInfo(model).objects : options_.objects;
  const std::string option =
      options_.objects.empty()
          ? model.string() +
                " was trained on an object this workdir lacks (choose with stages.levelset.objects or --objects)"
          : std::string("stages.levelset.objects");
  std::vector<StageItem> items = SingleItemOver(context, {"queries"}, requested, option, "levelset");
  // The shake test's options come from the relabel section, which need not be upstream.
  RelabelOptions relabel = RecipeRelabelOptions(context);
  const std::string shake = OptionsToJson(relabel).dump();
  std::vector<uint64_t> member_hashes;  // the model's first, then the ensemble's
  for (const fs::path& member : members) member_hashes.push_back(HashFile(member));
  for (auto& item : items) {
    Hasher hasher;
    hasher.Add(item.input_hash).Add(member_hashes[0]).Add(shake);
    for (size_t i = 1; i < member_hashes.size(); ++i) hasher.Add(member_hashes[i]);
    item.input_hash = hasher.Digest();
  }
  return items;
}

std::vector<fs::path> LevelSetStage::ItemOutputs(const StageContext& context, const StageItem&) const {
  return {context.stage_dir / "levelset.h5", context.stage_dir / "table.md", context.stage_dir / "table.csv"};
}

void LevelSetStage::Configure(const StageConfig& config) {
  StageWithOptions::Configure(config);
  given_model_in_cloud_frame_ = false;
  if (!options_.model.empty() && fs::exists(options_.model.front().path))
    given_model_in_cloud_frame_ = ReadModelInfo(options_.model.front().path).frame == PoseFrame::kCloud;
}

nlohmann::json LevelSetStage::FingerprintOptions() const {
  nlohmann::json options = StageWithOptions::FingerprintOptions();
  FingerprintModelAsOnePath(options, /*with_ensemble=*/true);
  return options;
}

std::vector<std::string> LevelSetStage::dependencies() const {
  if (options_.model.empty()) return {"export", "queries"};
  if (given_model_in_cloud_frame_) return {"queries", "render"};
  return {"queries"};
}

nlohmann::json LevelSetStage::RunItem(const StageContext& context, const StageItem&) {
  const std::vector<fs::path> members = FieldPaths(context, options_.model);
  const fs::path& model_path = members.front();
  const GraspField field = GraspField::LoadEnsemble(members);
  const GraspFieldInfo& info = field.info();
  const bool cloud_frame = info.frame == PoseFrame::kCloud;
  NGDF_CHECK_INPUT(cloud_frame || options_.descent.clearance_weight == 0,
                   "stages.levelset.clearance_weight: "
                       << model_path.string() << " works in the object frame, which has no cloud to keep clear of");
  NGDF_CHECK_INPUT(info.latent != LatentSource::kCached || field.has_encoder(),
                   model_path.string() << ": latent 'cached' but the file has no encoder to embed a new cloud");
  // The relabel stage's test, so "success" means what a positive label means.
  const RelabelOptions relabel = RecipeRelabelOptions(context);
  const std::vector<std::string> ids = options_.objects.empty() ? info.objects : options_.objects;
  std::vector<ObjectData> objects;
  std::vector<Sample> samples;
  const uint64_t seed = MixSeed(context.seed, 0x6c65766c00000000ULL + static_cast<uint64_t>(options_.seed));
  for (size_t o = 0; o < ids.size(); ++o) {
    objects.push_back(LoadObject(context, ids[o], info));
    DrawSamples(objects.back(), static_cast<int>(o), options_.samples, seed, samples);
  }
  // Every sample on its own: its own evaluator and latent, a shake tester per worker and object.
  const int workers = context.pool->size();
  std::vector<std::unique_ptr<GraspFieldEvaluator>> evaluators(static_cast<size_t>(workers));
  std::vector<std::vector<std::unique_ptr<ShakeTester>>> testers(static_cast<size_t>(workers));
  for (auto& per_worker : testers) per_worker.resize(objects.size());
  context.pool->ParallelFor(
      static_cast<int64_t>(samples.size()),
      [&](int64_t index, int worker) {
        Sample& sample = samples[size_t(index)];
        const ObjectData& data = objects[size_t(sample.object)];
        auto& evaluator = evaluators[size_t(worker)];
        if (!evaluator) evaluator = std::make_unique<GraspFieldEvaluator>(field);
        auto& tester = testers[size_t(worker)][size_t(sample.object)];
        if (options_.physics && !tester)
          tester = std::make_unique<ShakeTester>(data.object.mesh, DefaultFrankaHand(), relabel.shake);
        RunSample(sample, data, field, *evaluator, options_.descent, tester.get(), context.cancel);
      },
      context.cancel);
  return WriteResults(context, options_, members, info, objects, samples);
}

std::unique_ptr<Stage> MakeLevelSetStage() { return std::make_unique<LevelSetStage>(); }

}  // namespace ngdf
