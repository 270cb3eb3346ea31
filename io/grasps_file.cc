#include "io/grasps_file.h"

#include "core/error.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"
#include "io/object_file.h"

namespace ngdf {

namespace {

std::vector<double> Flatten(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<double> out(16 * poses.size());
  for (size_t i = 0; i < poses.size(); ++i) IsometryToRowMajor(poses[i], &out[16 * i]);
  return out;
}
std::vector<double> Flatten(const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> out(3 * points.size());
  for (size_t i = 0; i < points.size(); ++i)
    for (int d = 0; d < 3; ++d) out[3 * i + size_t(d)] = points[i][d];
  return out;
}
std::vector<Eigen::Isometry3d> Poses(const std::vector<double>& flat) {
  std::vector<Eigen::Isometry3d> poses(flat.size() / 16);
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = IsometryFromRowMajor(&flat[16 * i]);
  return poses;
}
std::vector<Eigen::Vector3d> Points(const std::vector<double>& flat) {
  std::vector<Eigen::Vector3d> points(flat.size() / 3);
  for (size_t i = 0; i < points.size(); ++i) points[i] = Eigen::Vector3d(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
  return points;
}

}  // namespace

void WriteGraspsFile(const std::filesystem::path& path, const GraspsRecord& r) {
  H5File file = CreateSchemaFile(path, kGraspsSchema, 1);
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "source", r.source);
  const uint64_t n = r.object_from_grasp.size();
  file.Write("grasps/object_from_grasp", Flatten(r.object_from_grasp), {n, 4, 4});
  if (!r.contacts.empty()) file.Write("grasps/contacts", Flatten(r.contacts), {n, 2, 3});
  file.Close();
}

GraspsRecord ReadGraspsFile(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kGraspsSchema, 1);
  GraspsRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.source = file.GetStringAttribute("", "source");
  r.object_from_grasp = Poses(file.Read<double>("grasps/object_from_grasp"));
  if (file.Exists("grasps/contacts")) r.contacts = Points(file.Read<double>("grasps/contacts"));
  return r;
}

void WriteValidGraspsFile(const std::filesystem::path& path, const ValidGraspsRecord& r) {
  H5File file = CreateSchemaFile(path, kValidGraspsSchema, 1);
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "positives", r.positives);
  file.SetAttribute("", "no_contact", r.no_contact);
  file.SetAttribute("", "rejected", r.rejected);
  file.SetAttribute("", "not_robust", r.not_robust);
  const uint64_t n = r.grasp_index.size();
  file.Write("valid/grasp_index", r.grasp_index, {n});
  file.Write("valid/object_from_grasp", Flatten(r.object_from_grasp), {n, 4, 4});
  file.Write("valid/contacts", Flatten(r.contacts), {n, 2, 3});
  file.Write("valid/normals", Flatten(r.normals), {n, 2, 3});
  file.Write("valid/cosine", r.cosine, {n});
  if (!r.offsets_held.empty()) file.Write("valid/offsets_held", r.offsets_held, {n});
  file.Close();
}

ValidGraspsRecord ReadValidGraspsFile(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kValidGraspsSchema, 1);
  ValidGraspsRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.positives = file.GetIntAttribute("", "positives");
  r.no_contact = file.GetIntAttribute("", "no_contact");
  r.rejected = file.GetIntAttribute("", "rejected");
  r.grasp_index = file.Read<int32_t>("valid/grasp_index");
  r.object_from_grasp = Poses(file.Read<double>("valid/object_from_grasp"));
  r.contacts = Points(file.Read<double>("valid/contacts"));
  r.normals = Points(file.Read<double>("valid/normals"));
  r.cosine = file.Read<double>("valid/cosine");
  if (file.HasAttribute("", "not_robust")) r.not_robust = file.GetIntAttribute("", "not_robust");
  if (file.Exists("valid/offsets_held")) r.offsets_held = file.Read<int32_t>("valid/offsets_held");
  return r;
}

}  // namespace ngdf
