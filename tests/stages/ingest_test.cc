#include "stages/ingest/ingest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/log.h"
#include "geometry/geometry.h"
#include "geometry/procedural_shapes.h"
#include "io/hdf5_file.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "pipeline/runner.h"
#include "stages/register.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::FakeAcronymObject;
using testing::FileBytes;
using testing::ScratchDir;
using testing::WriteFakeAcronymObject;

const StageRegistry& Registry() { return BuiltinStages(); }

class IngestTest : public ::testing::Test {
 protected:
  void SetUp() override { SetLogLevel(LogLevel::kError); }
  void TearDown() override { SetLogLevel(LogLevel::kInfo); }

  RunSummary RunRecipe(const std::string& objects, const std::string& ingest = "{}") {
    std::ofstream(dir_ / "r.yaml") << "workdir: work\nthreads: 2\nobjects: " << objects
                                   << "\nstages:\n  ingest: " << ingest << "\n";
    Pipeline pipeline(LoadRecipe(dir_ / "r.yaml"), Registry());
    return pipeline.Run({});
  }
  std::filesystem::path Output(const std::string& id) { return dir_ / "work" / "ingest" / (id + ".h5"); }

  ScratchDir dir_{"ingest"};
};

TEST_F(IngestTest, AcronymObjectsLandInTheObjectFrame) {
  const auto root = dir_ / "acronym";
  WriteFakeAcronymObject(root, {"Mug_a_0.001", "meshes/Mug/a.obj", 0.001, 12});
  WriteFakeAcronymObject(root, {"Bottle_b_0.002", "meshes/Bottle/b.obj", 0.002, 8});
  const RunSummary summary = RunRecipe("{source: acronym, root: acronym}");
  ASSERT_TRUE(summary.ok());

  const ObjectRecord mug = ReadObjectFile(Output("Mug_a_0.001"));
  EXPECT_EQ(mug.category, "Mug");
  EXPECT_EQ(mug.object_from_grasp.size(), 12u);
  EXPECT_EQ(mug.source_labels.size(), 12u);
  EXPECT_EQ(mug.source_labels[0], 1);
  EXPECT_EQ(mug.source_labels[1], 0);
  EXPECT_DOUBLE_EQ(mug.mass_kg, 0.2);
  // Mesh in metres, centred on its surface centroid; bbox = raw bbox x scale.
  const MeshLoadResult raw = LoadMesh(root / "meshes/Mug/a.obj");
  const MeshProperties raw_props = ComputeProperties(raw.mesh);
  EXPECT_LT(
      ((mug.properties.bbox_max - mug.properties.bbox_min) - 0.001 * (raw_props.bbox_max - raw_props.bbox_min)).norm(),
      1e-9);
  EXPECT_LT(ComputeProperties(mug.mesh).surface_centroid.norm(), 1e-12);
  EXPECT_LT((mug.mesh_from_object.translation() - 0.001 * raw_props.surface_centroid).norm(), 1e-9);
  // Grasps moved with the mesh: mesh_from_grasp = mesh_from_object * object_from_grasp.
  H5File source(root / "grasps/Mug_a_0.001.h5", H5File::Mode::kRead);
  const auto transforms = source.Read<double>("grasps/transforms");
  for (size_t g = 0; g < mug.object_from_grasp.size(); ++g) {
    const Eigen::Isometry3d original = IsometryFromRowMajor(&transforms[16 * g]);
    EXPECT_LT(((mug.mesh_from_object * mug.object_from_grasp[g]).matrix() - original.matrix()).norm(), 1e-12);
  }
}

TEST_F(IngestTest, SelectsByCategoryGlobAndLimit) {
  const auto root = dir_ / "acronym";
  WriteFakeAcronymObject(root, {"Mug_a_0.001", "meshes/Mug/a.obj"});
  WriteFakeAcronymObject(root, {"Mug_b_0.001", "meshes/Mug/b.obj"});
  WriteFakeAcronymObject(root, {"Bowl_c_0.001", "meshes/Bowl/c.obj"});
  RunRecipe("{source: acronym, root: acronym, categories: [Mug], exclude: ['*_b_*']}");
  EXPECT_TRUE(std::filesystem::exists(Output("Mug_a_0.001")));
  EXPECT_FALSE(std::filesystem::exists(Output("Mug_b_0.001")));
  EXPECT_FALSE(std::filesystem::exists(Output("Bowl_c_0.001")));
}

TEST_F(IngestTest, BadObjectsFailAloneWithMessagesNamingTheCulprit) {
  const auto root = dir_ / "acronym";
  WriteFakeAcronymObject(root, {"Mug_good_0.001", "meshes/Mug/good.obj"});
  FakeAcronymObject truncated{"Mug_cut_0.001", "meshes/Mug/cut.obj"};
  truncated.truncate = true;
  FakeAcronymObject nan{"Mug_nan_0.001", "meshes/Mug/nan.obj"};
  nan.nan_transform = true;
  FakeAcronymObject missing{"Mug_gone_0.001", "meshes/Mug/gone.obj"};
  missing.missing_mesh = true;
  for (const auto& o : {truncated, nan, missing}) WriteFakeAcronymObject(root, o);

  const RunSummary summary = RunRecipe("{source: acronym, root: acronym}");
  EXPECT_EQ(summary.failed_items(), 3);
  EXPECT_TRUE(std::filesystem::exists(Output("Mug_good_0.001")));
  std::map<std::string, std::string> errors(summary.stages[0].failures.begin(), summary.stages[0].failures.end());
  EXPECT_NE(errors["Mug_cut_0.001"].find("Mug_cut_0.001.h5: not a readable HDF5 file"), std::string::npos)
      << errors["Mug_cut_0.001"];
  EXPECT_NE(errors["Mug_nan_0.001"].find("Mug_nan_0.001.h5: grasps/transforms[3] is not a rigid transform: not finite"),
            std::string::npos)
      << errors["Mug_nan_0.001"];
  EXPECT_NE(errors["Mug_gone_0.001"].find("object/file names 'meshes/Mug/gone.obj', which does not exist"),
            std::string::npos)
      << errors["Mug_gone_0.001"];
  for (const auto& [id, error] : errors) EXPECT_EQ(error.find('\n'), std::string::npos) << "one line: " << error;
  // No output for a failed object, so nothing downstream can trust it.
  EXPECT_FALSE(std::filesystem::exists(Output("Mug_nan_0.001")));
}

// Issue 24, 8: sizes out of range fail that object at ingest, naming the file and the numbers.
TEST_F(IngestTest, OutOfRangeMagnitudesFailTheObjectAtIngest) {
  const auto root = dir_ / "acronym";
  WriteFakeAcronymObject(root, {"Mug_good_0.001", "meshes/Mug/good.obj"});
  FakeAcronymObject far{"Mug_far_0.001", "meshes/Mug/far.obj"};
  far.far_transform = true;
  FakeAcronymObject huge{"Mug_huge_1000", "meshes/Mug/huge.obj"};
  huge.scale_error = 1e6;  // a scale of 1e3 for a mesh in millimetres
  for (const auto& o : {far, huge}) WriteFakeAcronymObject(root, o);
  const RunSummary summary = RunRecipe("{source: acronym, root: acronym}");
  EXPECT_EQ(summary.failed_items(), 2);
  EXPECT_TRUE(std::filesystem::exists(Output("Mug_good_0.001")));
  std::map<std::string, std::string> errors(summary.stages[0].failures.begin(), summary.stages[0].failures.end());
  EXPECT_NE(errors["Mug_far_0.001"].find("Mug_far_0.001.h5: grasps/transforms[2] puts the hand"), std::string::npos)
      << errors["Mug_far_0.001"];
  EXPECT_NE(errors["Mug_huge_1000"].find("above stages.ingest.max_object_size_m"), std::string::npos)
      << errors["Mug_huge_1000"];
}

TEST_F(IngestTest, ProceduralObjectsAreWatertightWithMass) {
  const RunSummary summary =
      RunRecipe("{source: procedural, kinds: [mug, bowl], count: 2, segments: 24}", "{require_watertight: true}");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary.stages[0].items_done, 4);
  const ObjectRecord bowl = ReadObjectFile(Output("procedural_bowl_001"));
  EXPECT_EQ(bowl.category, "Bowl");
  EXPECT_TRUE(bowl.properties.topology.watertight());
  EXPECT_NEAR(bowl.mass_kg, 150.0 * bowl.properties.volume, 1e-12);
  EXPECT_TRUE(bowl.object_from_grasp.empty());
}

TEST_F(IngestTest, BareMeshesTakeScaleIdsAndMasses) {
  const auto root = dir_ / "meshes";
  for (const char* name : {"cup", "jar"}) {
    std::filesystem::create_directories(root / name);
    TriangleMesh mesh = RevolveProfile({{0, 0}, {40, 0}, {40, 90}, {0, 90}}, 16);  // millimetres
    SaveMeshObj(mesh, root / name / "textured.obj");
  }
  std::ofstream(dir_ / "mass.json") << R"({"cup": 0.25})";
  ASSERT_TRUE(RunRecipe("{source: meshes, root: meshes, pattern: '*/textured.obj', id_from: folder, scale: 0.001, "
                        "mass_file: mass.json}")
                  .ok());
  const ObjectRecord cup = ReadObjectFile(Output("cup"));
  EXPECT_DOUBLE_EQ(cup.mass_kg, 0.25);
  EXPECT_NEAR(cup.properties.bbox_max.z() - cup.properties.bbox_min.z(), 0.09, 1e-12);
  const ObjectRecord jar = ReadObjectFile(Output("jar"));
  EXPECT_NEAR(jar.mass_kg, 150.0 * jar.properties.volume, 1e-12);  // not in the mass file
}

// canonical_turn: farthest_along_x turns a mug that faces another way back so its handle lies
// along +x; the grasps turn with the mesh, and the default leaves the fingerprint as it was.
TEST_F(IngestTest, CanonicalTurnPutsTheHandleAlongX) {
  const TriangleMesh mug = MakeProceduralObject("mug", 3, 48);
  EXPECT_NEAR(FarthestAlongXTurn(mug), 0.0, 0.03);  // the procedural handle is built on +x
  const auto root = dir_ / "meshes";
  std::filesystem::create_directories(root);
  TriangleMesh turned = mug;
  TransformMesh(turned, Eigen::Isometry3d(Eigen::AngleAxisd(2.3, Eigen::Vector3d::UnitZ())));
  EXPECT_NEAR(FarthestAlongXTurn(turned), 2.3, 0.03);
  SaveMeshObj(turned, root / "mug.obj");
  ASSERT_TRUE(RunRecipe("{source: meshes, root: meshes}").ok());
  const ObjectRecord plain = ReadObjectFile(Output("mug"));
  const std::string fingerprint = nlohmann::json::parse(FileBytes(dir_ / "work/ingest/manifest.json"))["fingerprint"];
  ASSERT_TRUE(RunRecipe("{source: meshes, root: meshes}", "{canonical_turn: none}").ok());
  EXPECT_EQ(nlohmann::json::parse(FileBytes(dir_ / "work/ingest/manifest.json"))["fingerprint"], fingerprint);
  const RunSummary summary = RunRecipe("{source: meshes, root: meshes}", "{canonical_turn: farthest_along_x}");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary.stages[0].items_done, 1);  // another fingerprint: redone
  const ObjectRecord canonical = ReadObjectFile(Output("mug"));
  EXPECT_NEAR(FarthestAlongXTurn(canonical.mesh), 0.0, 0.03);
  const Eigen::Matrix3d turn = canonical.mesh_from_object.linear();
  EXPECT_NEAR(std::atan2(turn(1, 0), turn(0, 0)), 2.3, 0.03);
  EXPECT_NEAR((canonical.mesh_from_object.translation() - plain.mesh_from_object.translation()).norm(), 0, 1e-12);
  EXPECT_NEAR(turn(2, 2), 1.0, 1e-12);
  // The same mesh, vertex by vertex, in the two object frames.
  for (Eigen::Index v = 0; v < canonical.mesh.vertices.rows(); ++v)
    EXPECT_LT((canonical.mesh_from_object * Eigen::Vector3d(canonical.mesh.vertices.row(v)) -
               plain.mesh_from_object * Eigen::Vector3d(plain.mesh.vertices.row(v)))
                  .norm(),
              1e-9);
}

// Issue 24, 7 and 12: a symlink loop fails its own object, a name that is not UTF-8 is skipped,
// the other objects go on; a selection that matches nothing is an error naming the globs.
TEST_F(IngestTest, OneUnreadableNameDoesNotStopTheOtherObjects) {
  const auto root = dir_ / "meshes";
  std::filesystem::create_directories(root);
  SaveMeshObj(RevolveProfile({{0, 0}, {40, 0}, {40, 90}, {0, 90}}, 16), root / "cup.obj");
  std::filesystem::create_symlink("loop_b.obj", root / "loop_a.obj");
  std::filesystem::create_symlink("loop_a.obj", root / "loop_b.obj");
  std::ofstream(root / std::string("bad\xff.obj")) << "not read";
  const RunSummary summary = RunRecipe("{source: meshes, root: meshes, pattern: '*.obj', scale: 0.001}");
  EXPECT_TRUE(std::filesystem::exists(Output("cup")));
  std::map<std::string, std::string> errors(summary.stages[0].failures.begin(), summary.stages[0].failures.end());
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors["loop_a"].find("loop_a.obj"), std::string::npos) << errors["loop_a"];
  EXPECT_EQ(summary.stages[0].items_total, 3);  // cup, loop_a, loop_b; the bad name skipped
  try {
    RunRecipe("{source: meshes, root: meshes, pattern: '*.stl', scale: 0.001}");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("objects: no object matches"), std::string::npos) << e.what();
  }
}

// Issue 24, 12: a grasp file's object/file may not leave objects.root.
TEST_F(IngestTest, MeshPathsOutsideTheRootAreRefused) {
  const auto root = dir_ / "acronym";
  WriteFakeAcronymObject(root, {"Mug_good_0.001", "meshes/Mug/good.obj"});
  FakeAcronymObject up{"Mug_up_0.001", "../../../../etc/hostname"};
  up.missing_mesh = true;
  FakeAcronymObject absolute{"Mug_abs_0.001", "/etc/passwd"};
  absolute.missing_mesh = true;
  for (const auto& o : {up, absolute}) WriteFakeAcronymObject(root, o);
  const RunSummary summary = RunRecipe("{source: acronym, root: acronym}");
  EXPECT_EQ(summary.failed_items(), 2);
  for (const auto& [id, error] : summary.stages[0].failures)
    EXPECT_NE(error.find("which is outside objects.root"), std::string::npos) << id << ": " << error;
}

TEST_F(IngestTest, OptionsThatDoNotFitTheSourceAreRejected) {
  try {
    RunRecipe("{source: meshes, root: meshes, categories: [Mug]}");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'objects.categories' applies to source acronym only"), std::string::npos);
  }
  try {
    RunRecipe("{source: procedural, kind: [mug]}");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'objects.kind'; did you mean 'objects.kinds'?"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(IngestTest, SharedAcronymMugMatchesTheReference) {
  const auto shared = testing::SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "shared data not found (set NGDF_SHARED_DATA)";
  const std::string id = "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903";
  ASSERT_TRUE(
      RunRecipe("{source: acronym, root: " + (shared / "acronym").string() + ", include: ['" + id + "']}").ok());
  const ObjectRecord mug = ReadObjectFile(Output(id));
  EXPECT_EQ(mug.object_from_grasp.size(), 2000u);
  int positives = 0;
  for (int8_t label : mug.source_labels) positives += label;
  EXPECT_EQ(positives, 1290);
  const MeshLoadResult raw = LoadMesh(shared / "acronym/meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj");
  const MeshProperties raw_props = ComputeProperties(raw.mesh);
  const Eigen::Vector3d expected = (raw_props.bbox_max - raw_props.bbox_min) * mug.scale;
  EXPECT_LT(((mug.properties.bbox_max - mug.properties.bbox_min) - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_DOUBLE_EQ(
      mug.scale,
      H5File(shared / "acronym/grasps" / (id + ".h5"), H5File::Mode::kRead).ReadScalar<double>("object/scale"));
}

}  // namespace
}  // namespace ngdf
