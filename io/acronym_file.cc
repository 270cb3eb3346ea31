#include "io/acronym_file.h"

#include <cmath>

#include "core/error.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"

namespace ngdf {

namespace fs = std::filesystem;

namespace {

AcronymGrasps ReadAcronymGraspsHere(const fs::path& path, int64_t max_grasps, double rigid_tolerance) {
  const std::string file = path.string();
  const H5File grasps(path, H5File::Mode::kRead);
  AcronymGrasps out;
  Shape shape;
  const std::vector<double> transforms = grasps.Read<double>("grasps/transforms", &shape);
  if (shape.size() != 3 || shape[1] != 4 || shape[2] != 4)
    throw InputError(file + ": dataset 'grasps/transforms' has shape " + ShapeToString(shape) + ", expected (N, 4, 4)");
  out.grasps_in_file = static_cast<int64_t>(shape[0]);
  const int64_t count = max_grasps > 0 ? std::min(out.grasps_in_file, max_grasps) : out.grasps_in_file;
  for (int64_t g = 0; g < count; ++g) {
    const Eigen::Matrix4d m = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&transforms[16 * g]);
    const std::string problem = RigidTransformProblem(m, rigid_tolerance);
    if (!problem.empty())
      throw InputError(file + ": grasps/transforms[" + std::to_string(g) + "] is not a rigid transform: " + problem);
    Eigen::Isometry3d pose;
    pose.matrix() = m;
    pose.linear() = ProjectToRotation(m.topLeftCorner<3, 3>());
    out.mesh_from_grasp.push_back(pose);
  }
  const std::string labels_name = "grasps/qualities/flex/object_in_gripper";
  if (grasps.Exists(labels_name)) {
    const auto labels = grasps.Read<int64_t>(labels_name);
    if (labels.size() != shape[0])
      throw InputError(file + ": " + labels_name + " has " + std::to_string(labels.size()) + " labels for " +
                       std::to_string(shape[0]) + " grasps");
    for (int64_t g = 0; g < count; ++g) out.flex_labels.push_back(labels[static_cast<size_t>(g)] != 0 ? 1 : 0);
  }
  out.mesh_file = grasps.ReadString("object/file");
  out.scale = grasps.ReadScalar<double>("object/scale");
  if (!(out.scale > 0) || !std::isfinite(out.scale))
    throw InputError(file + ": object/scale must be a positive number");
  for (const auto& [name, value] :
       {std::pair{"object/mass", &out.mass_kg}, std::pair{"object/friction", &out.friction}}) {
    if (!grasps.Exists(name)) continue;
    const double v = grasps.ReadScalar<double>(name);
    if (!std::isfinite(v) || v < 0) throw InputError(file + ": " + name + " must be a finite number >= 0");
    *value = v;
  }
  return out;
}

}  // namespace

// Files from outside the workspace: libhdf5's own bugs contained (ReadUntrustedHdf5).
AcronymGrasps ReadAcronymGrasps(const fs::path& path, int64_t max_grasps, double rigid_tolerance) {
  return ReadUntrustedHdf5(path, [&] { return ReadAcronymGraspsHere(path, max_grasps, rigid_tolerance); });
}

std::string ReadAcronymMeshFile(const fs::path& path) {
  return ReadUntrustedHdf5(path, [&] { return H5File(path, H5File::Mode::kRead).ReadString("object/file"); });
}

fs::path AcronymMeshPath(const fs::path& grasp_file, const fs::path& root, const std::string& mesh_file) {
  const fs::path inside = fs::path(mesh_file).lexically_normal();
  if (fs::path(mesh_file).is_absolute() || inside.empty() || *inside.begin() == "..")
    throw InputError(grasp_file.string() + ": object/file names '" + mesh_file +
                     "', which is outside objects.root; ACRONYM mesh paths are relative to the root");
  return (root / mesh_file).lexically_normal();
}

}  // namespace ngdf
