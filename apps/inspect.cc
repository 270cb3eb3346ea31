#include "apps/inspect.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "field/network_frame.h"
#include "geometry/geometry.h"
#include "io/clouds_file.h"
#include "io/hdf5_file.h"
#include "io/labels_file.h"
#include "io/latents_file.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "io/point_cloud_io.h"
#include "io/queries_file.h"
#include "pipeline/manifest.h"
#include "rendering/cloud_render.h"
#include "viz/previews.h"

namespace ngdf {
namespace fs = std::filesystem;

namespace {

std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << std::setprecision(6) << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

void PrintMeshProperties(const MeshProperties& p, std::ostream& out) {
  out << "  bbox min     " << Vec(p.bbox_min) << " m\n";
  out << "  bbox max     " << Vec(p.bbox_max) << " m\n";
  out << "  extent       " << Vec(p.bbox_max - p.bbox_min) << " m\n";
  out << "  area         " << p.area << " m^2\n";
  out << "  volume       " << p.volume << " m^3\n";
  out << "  topology     " << p.topology.Describe() << "\n";
}

void InspectObject(const fs::path& path, std::ostream& out) {
  const ObjectRecord r = ReadObjectFile(path);
  out << path.string() << ": ngdf.object v" << kObjectSchemaVersion << "\n";
  out << "  object_id    " << r.object_id << "\n";
  out << "  category     " << (r.category.empty() ? "-" : r.category) << "\n";
  out << "  source       " << r.source << "\n";
  if (!r.source_mesh.empty()) out << "  source mesh  " << r.source_mesh << "\n";
  if (!r.source_grasps.empty()) out << "  source file  " << r.source_grasps << "\n";
  out << "  scale        " << std::setprecision(10) << r.scale << std::setprecision(6) << "\n";
  out << "  mass         " << r.mass_kg << " kg, friction " << r.friction << "\n";
  out << "  mesh         " << r.mesh.num_vertices() << " vertices, " << r.mesh.num_faces() << " faces\n";
  out << " in the object frame (origin at the surface centroid):\n";
  PrintMeshProperties(r.properties, out);
  out << "  centroid in the scaled mesh frame " << Vec(r.mesh_from_object.translation()) << " m\n";
  // The object frame may be turned (stages.ingest.canonical_turn): the box of the vertices moved back.
  const Vertices in_mesh_frame = (r.mesh.vertices * r.mesh_from_object.linear().transpose()).rowwise() +
                                 r.mesh_from_object.translation().transpose();
  out << "  bbox in the scaled mesh frame     " << Vec(in_mesh_frame.colwise().minCoeff().transpose()) << " .. "
      << Vec(in_mesh_frame.colwise().maxCoeff().transpose()) << " m\n";
  const Eigen::Matrix3d turn = r.mesh_from_object.linear();
  if (!turn.isIdentity(1e-12))
    out << "  object frame turned about z by    " << std::atan2(turn(1, 0), turn(0, 0)) * 180 / M_PI << " deg\n";
  int positives = 0;
  for (int8_t l : r.source_labels) positives += l;
  out << "  grasps       " << r.object_from_grasp.size() << "\n";
  if (!r.source_labels.empty())
    out << "  FleX labels  " << positives << " positive, " << (r.source_labels.size() - positives) << " negative\n";
}

void InspectAcronym(const H5File& file, std::ostream& out) {
  const Shape shape = file.DatasetShape("grasps/transforms");
  out << file.path().string() << ": ACRONYM grasp file\n";
  out << "  grasps       " << shape.at(0) << "\n";
  if (file.Exists("grasps/qualities/flex/object_in_gripper")) {
    const auto labels = file.Read<int64_t>("grasps/qualities/flex/object_in_gripper");
    int64_t positives = 0;
    for (int64_t l : labels) positives += l != 0;
    out << "  FleX labels  " << positives << " positive, " << labels.size() - positives << " negative\n";
  }
  if (file.Exists("object/file")) out << "  mesh         " << file.ReadString("object/file") << "\n";
  if (file.Exists("object/scale"))
    out << "  scale        " << std::setprecision(10) << file.ReadScalar<double>("object/scale") << "\n";
  if (file.Exists("object/mass")) out << "  mass         " << file.ReadScalar<double>("object/mass") << " kg\n";
}

void ListTree(const H5File& file, const std::string& group, std::ostream& out, int depth) {
  for (const auto& name : file.List(group)) {
    const std::string child = group == "/" ? "/" + name : group + "/" + name;
    out << std::string(static_cast<size_t>(2 * depth + 2), ' ') << name;
    if (file.IsDataset(child)) {
      out << "  " << ShapeToString(file.DatasetShape(child)) << "\n";
    } else {
      out << "/\n";
      ListTree(file, child, out, depth + 1);
    }
  }
}

// The 2x2 table of Bullet labels against FleX labels, and the two conditional rates.
void PrintFlexTable(const std::string& title, const int64_t t[2][2], std::ostream& out) {
  const int64_t flex_success = t[1][0] + t[1][1], flex_fail = t[0][0] + t[0][1];
  char line[256];
  std::snprintf(line, sizeof(line),
                "  %-8s FleX success: %6lld bullet success, %6lld bullet fail; FleX fail: %6lld bullet success, %6lld "
                "bullet fail\n",
                title.c_str(), (long long)t[1][1], (long long)t[1][0], (long long)t[0][1], (long long)t[0][0]);
  out << line;
  std::snprintf(line, sizeof(line),
                "  %-8s P(bullet success | FleX success) = %.3f, P(bullet success | FleX failure) = %.3f\n", "",
                flex_success ? double(t[1][1]) / double(flex_success) : 0.0,
                flex_fail ? double(t[0][1]) / double(flex_fail) : 0.0);
  out << line;
}

void InspectLabels(const fs::path& path, std::ostream& out, const InspectOptions& options) {
  const LabelsRecord r = ReadLabelsFile(path);
  out << path.string() << ": ngdf.labels v" << kLabelsSchemaVersion << "\n";
  out << "  object_id    " << r.object_id << "\n";
  int64_t counts[6] = {0, 0, 0, 0, 0, 0}, table[2][2] = {{0, 0}, {0, 0}}, done = 0;
  for (size_t g = 0; g < r.success.size(); ++g) {
    counts[std::clamp<int>(r.phase[g], 0, 5)] += 1;
    done += r.done[g];
    if (!r.source_labels.empty()) table[r.source_labels[g] != 0][r.success[g] != 0] += 1;
  }
  out << "  grasps       " << r.success.size() << " (" << done << " tested)\n";
  out << "  outcome     ";
  for (int p = 0; p < 6; ++p) out << " " << PhaseName(p) << " " << counts[p];
  out << "\n";
  if (!r.source_labels.empty()) PrintFlexTable("", table, out);
  if (options.png_dir.empty()) return;
  // A few successes and a few failures, evenly spread over the grasps.
  const ObjectRecord object = ReadObjectFile(path.parent_path() / r.object_file);
  std::vector<Eigen::Isometry3d> shown;
  std::vector<int8_t> shown_success;
  for (int want : {1, 0}) {
    int taken = 0;
    for (size_t g = 0; g < r.success.size() && taken < 4; g += std::max<size_t>(1, r.success.size() / 97)) {
      if (r.success[g] != want) continue;
      shown.push_back(object.object_from_grasp[g]);
      shown_success.push_back(r.success[g]);
      ++taken;
    }
  }
  fs::create_directories(options.png_dir);
  const fs::path png = options.png_dir / (path.stem().string() + "_grasps.png");
  WriteGraspPreview(object.mesh, shown, shown_success, png);
  out << "  wrote " << png.string() << " (" << shown.size() << " grasps: green held, red lost)\n";
}

void InspectManifest(const fs::path& path, std::ostream& out) {
  const Manifest m = ReadManifest(path);
  int done = 0, failed = 0;
  for (const auto& [id, item] : m.items) (item.status == ItemStatus::kDone ? done : failed) += 1;
  out << path.string() << ": manifest of stage '" << m.stage << "' (ngdf " << m.ngdf_version << ")\n";
  out << "  fingerprint  " << m.fingerprint << "\n";
  out << "  items        " << done << " done, " << failed << " failed\n";
  // Stages that compare with FleX (relabel) report per category and overall.
  std::map<std::string, std::array<int64_t, 4>> tables;
  for (const auto& [id, item] : m.items) {
    if (!item.summary.is_object() || !item.summary.contains("flex_table")) continue;
    const auto& t = item.summary["flex_table"];
    const std::array<int64_t, 4> cells{
        t.value("flex_fail_bullet_fail", int64_t{0}), t.value("flex_fail_bullet_success", int64_t{0}),
        t.value("flex_success_bullet_fail", int64_t{0}), t.value("flex_success_bullet_success", int64_t{0})};
    for (const std::string& key : {id.substr(0, id.find('_')), std::string("overall")})
      for (int c = 0; c < 4; ++c) tables[key][size_t(c)] += cells[size_t(c)];
  }
  for (const auto& [key, cells] : tables) {
    const int64_t t[2][2] = {{cells[0], cells[1]}, {cells[2], cells[3]}};
    PrintFlexTable(key, t, out);
  }
  // The filter reports its pass rate among Bullet positives per category.
  std::map<std::string, std::array<int64_t, 4>> passes;  // positives, valid, no contact, not robust
  for (const auto& [id, item] : m.items) {
    if (!item.summary.is_object() || !item.summary.contains("valid")) continue;
    for (const std::string& key : {id.substr(0, id.find('_')), std::string("overall")}) {
      passes[key][0] += item.summary.value("bullet_positives", int64_t{0});
      passes[key][1] += item.summary.value("valid", int64_t{0});
      passes[key][2] += item.summary.value("no_contact", int64_t{0});
      passes[key][3] += item.summary.value("not_robust", int64_t{0});
    }
  }
  for (const auto& [key, p] : passes) {
    char line[260];
    std::snprintf(line, sizeof(line),
                  "  %-14s %7lld Bullet positives, %7lld pass the filter (%.3f), %lld without pad contact", key.c_str(),
                  (long long)p[0], (long long)p[1], p[0] ? double(p[1]) / double(p[0]) : 0.0, (long long)p[2]);
    out << line;
    if (p[3] > 0) out << ", " << p[3] << " dropped by the robustness test";
    out << "\n";
  }
  for (const auto& [id, item] : m.items)
    if (item.status == ItemStatus::kFailed) out << "  failed: " << id << ": " << item.error << "\n";
}

void InspectClouds(const fs::path& path, std::ostream& out, const InspectOptions& options) {
  const CloudsRecord r = ReadCloudsFile(path);
  out << path.string() << ": ngdf.clouds v" << kCloudsSchemaVersion << "\n";
  out << "  object_id    " << r.object_id << " (mesh: " << r.object_file << ")\n";
  const size_t points = r.samples.empty() ? 0 : size_t(r.samples[0].points.rows());
  out << "  clouds       " << r.samples.size() << " of " << points
      << " points (network frame: cloud mean, world axes)\n";
  out << "  cameras      " << r.cameras.size();
  if (!r.cameras.empty())
    out << ", " << r.cameras[0].width << "x" << r.cameras[0].height << ", fx " << r.cameras[0].fx << ", near "
        << r.cameras[0].near_m << " m, far " << r.cameras[0].far_m << " m";
  out << "\n";
  for (size_t c = 0; c < r.cameras.size(); ++c)
    out << "    camera " << c << " at " << Vec(r.cameras[c].world_from_camera.translation()) << "\n";
  int redraws = 0;
  double merged = 0;
  std::vector<int> per_camera(r.cameras.size(), 0);
  for (const auto& s : r.samples) {
    redraws += s.attempts - 1;
    merged += s.merged_points;
    for (int8_t c : s.camera_index) per_camera[size_t(c)] += 1;
  }
  out << "  merged       " << (r.samples.empty() ? 0.0 : merged / double(r.samples.size()))
      << " points per cloud before sampling on average\n";
  out << "  redraws      " << redraws << " (samples drawn again for seeing too few points)\n";
  out << "  points by camera:";
  for (int n : per_camera) out << " " << n;
  out << "\n";
  if (options.png_dir.empty() && options.export_path.empty()) return;
  if (options.sample < 0 || options.sample >= int(r.samples.size()))
    throw InputError(path.string() + ": --sample " + std::to_string(options.sample) + " is out of range (0.." +
                     std::to_string(int(r.samples.size()) - 1) + ")");
  const CloudSample& sample = r.samples[size_t(options.sample)];
  if (!options.export_path.empty()) {
    SavePointCloud(sample.points, options.export_path);
    out << "  wrote " << options.export_path.string() << "\n";
  }
  if (!options.png_dir.empty()) {
    fs::create_directories(options.png_dir);
    const std::string stem = path.stem().string() + "_sample" + std::to_string(options.sample);
    const ObjectRecord object = ReadObjectFile(path.parent_path() / r.object_file);
    WriteDepthPreview(RenderViews(object.mesh, sample.world_from_object, r.cameras),
                      options.png_dir / (stem + "_depth.png"));
    WriteCloudPreview(sample.points, sample.camera_index, options.png_dir / (stem + "_cloud.png"));
    out << "  wrote " << (options.png_dir / (stem + "_depth.png")).string() << " and " << stem << "_cloud.png\n";
  }
}

void InspectQueries(const fs::path& path, std::ostream& out) {
  const QueriesRecord r = ReadQueriesFile(path);
  int64_t positives = 0, validation = 0, flipped = 0;
  for (int64_t i = 0; i < r.rows(); ++i) {
    positives += r.is_positive[size_t(i)];
    validation += r.validation[size_t(i)];
    flipped += r.flipped[size_t(i)];
  }
  out << path.string() << ": ngdf.queries v" << kQueriesSchemaVersion << "\n";
  out << "  object_id    " << r.object_id << "\n";
  out << "  rows         " << r.rows() << " (" << r.rows() - positives << " queries within " << r.radius_m << " m, "
      << positives << " positives at distance 0)\n";
  out << "  positives    " << r.positives.size() << " grasps labelled against, symmetric "
      << (r.symmetric ? "yes" : "no") << " (" << flipped << " rows nearest to a half-turned grasp)\n";
  out << "  validation   " << validation << " rows\n";
  out << "  mean control-point distance to the nearest positive:\n";
  int64_t peak = 1;
  for (int64_t c : r.histogram_counts) peak = std::max(peak, c);
  for (size_t b = 0; b < r.histogram_counts.size(); ++b) {
    if (r.histogram_counts[b] == 0) continue;
    char label[64];
    if (b + 1 < r.histogram_edges.size())
      std::snprintf(label, sizeof(label), "    %5.3f-%5.3f m", r.histogram_edges[b], r.histogram_edges[b + 1]);
    else
      std::snprintf(label, sizeof(label), "    >= %5.3f m   ", r.histogram_edges.back());
    out << label << " " << std::setw(8) << r.histogram_counts[b] << " "
        << std::string(size_t(40 * r.histogram_counts[b] / peak), '#') << "\n";
  }
}

void InspectLatents(const fs::path& path, std::ostream& out) {
  const LatentsRecord r = ReadLatentsFile(path);
  out << path.string() << ": ngdf.latents v" << kLatentsSchemaVersion << "\n";
  out << "  object_id    " << r.object_id << "\n";
  out << "  encoder      " << r.encoder_stamp << "\n";
  out << "  latents      " << r.samples() << " clouds x " << r.latent_dim << " (" << r.latent_dim / 3
      << " 3-vectors)\n";
  if (r.samples() == 0) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::array<int64_t, 4> ranks{};
  for (int64_t i = 0; i < r.samples(); ++i) {
    const Eigen::Vector3d fractions = LatentEigenvalueFractions(r.latents.data() + i * r.latent_dim, r.latent_dim);
    mean += fractions;
    ++ranks[size_t(LatentRank(fractions))];
  }
  mean /= double(r.samples());
  out << std::setprecision(6) << "  eigenvalue fractions of sum z z^T, mean over the clouds: " << mean[0] << " / "
      << mean[1] << " / " << mean[2] << "\n";
  out << "  rank (fractions >= 0.01): " << ranks[1] << " clouds rank 1, " << ranks[2] << " rank 2, " << ranks[3]
      << " rank 3";
  if (ranks[0] > 0) out << ", " << ranks[0] << " zero";
  out << "\n";
}

void InspectPointCloud(const fs::path& path, std::ostream& out) {
  const LoadedCloud cloud = LoadPointCloud(path);
  out << path.string() << ": point cloud, " << cloud.points.rows() << " points";
  if (cloud.non_finite > 0) out << " (" << cloud.non_finite << " not finite, dropped)";
  out << ", file units\n";
  if (cloud.points.rows() == 0) return;
  const Eigen::Vector3d low = cloud.points.colwise().minCoeff().cast<double>().transpose();
  const Eigen::Vector3d high = cloud.points.colwise().maxCoeff().cast<double>().transpose();
  const Eigen::Vector3d mean = cloud.points.cast<double>().colwise().mean().transpose();
  out << "  bounds       " << Vec(low) << " .. " << Vec(high) << "\n";
  out << "  mean         " << Vec(mean) << "\n";
}

void InspectHdf5(const fs::path& path, std::ostream& out, const InspectOptions& options) {
  H5File file(path, H5File::Mode::kRead);
  const std::string schema = file.HasAttribute("", "schema") ? file.GetStringAttribute("", "schema") : "";
  if (schema == kObjectSchema) {
    file.Close();
    return InspectObject(path, out);
  }
  if (schema == kLabelsSchema) {
    file.Close();
    return InspectLabels(path, out, options);
  }
  if (schema == kQueriesSchema) {
    file.Close();
    return InspectQueries(path, out);
  }
  if (schema == kCloudsSchema) {
    file.Close();
    return InspectClouds(path, out, options);
  }
  if (schema == kLatentsSchema) {
    file.Close();
    return InspectLatents(path, out);
  }
  if (file.Exists("grasps/transforms") && file.Exists("object/file")) return InspectAcronym(file, out);
  out << path.string() << ": HDF5 file";
  if (file.HasAttribute("", "schema")) out << " (" << file.GetStringAttribute("", "schema") << ")";
  out << "\n";
  ListTree(file, "/", out, 0);
}

}  // namespace

void InspectFile(const fs::path& path, std::ostream& out, const InspectOptions& options) {
  if (!fs::exists(path)) throw InputError(path.string() + ": no such file");
  const std::string extension = path.extension().string();
  if (extension == ".json") return InspectManifest(path, out);
  if (extension == ".h5" || extension == ".hdf5") {
    // Any file a user names: the whole inspection runs first in a child with its output
    // discarded, so a crash inside libhdf5 becomes this file's error (ReadUntrustedHdf5).
    ProbeUntrustedHdf5(path, [&] {
      std::ostringstream discarded;
      InspectHdf5(path, discarded, options);
    });
    return InspectHdf5(path, out, options);
  }
  if (extension == ".pcd") return InspectPointCloud(path, out);
  // Anything else: try it as a mesh (a .ply without faces is a point cloud).
  MeshLoadResult loaded;
  try {
    loaded = LoadMesh(path);
  } catch (const InputError&) {
    if (extension != ".ply") throw;
    return InspectPointCloud(path, out);
  }
  for (const auto& warning : loaded.warnings) out << "  warning: " << warning << "\n";
  out << path.string() << ": mesh, " << loaded.mesh.num_vertices() << " vertices, " << loaded.mesh.num_faces()
      << " faces (" << loaded.merged_vertices << " duplicate vertices merged), file units\n";
  const MeshProperties p = ComputeProperties(loaded.mesh);
  PrintMeshProperties(p, out);
  out << "  centroid     " << Vec(p.surface_centroid) << "\n";
}

}  // namespace ngdf
