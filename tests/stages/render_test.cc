#include "stages/render/render.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "core/error.h"
#include "core/log.h"
#include "geometry/geometry.h"
#include "geometry/procedural_shapes.h"
#include "io/mesh_io.h"
#include "pipeline/runner.h"
#include "stages/register.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::ScratchDir;

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  // Ericson, Real-Time Collision Detection 5.1.5.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * vb * denom + ac * vc * denom)).norm();
}

ObjectRecord MakeObject(TriangleMesh mesh, const std::string& id) {
  OrientOutward(mesh);
  ObjectRecord object;
  object.object_id = id;
  const MeshProperties props = ComputeProperties(mesh);
  TransformMesh(mesh, Translation(-props.surface_centroid));
  object.mesh = mesh;
  object.properties = ComputeProperties(object.mesh);
  return object;
}

// Every point within 1 mm of the surface, on a face whose outward normal looks at its camera.
void ExpectPointsOnVisibleSurface(const ObjectRecord& object, const CloudSample& sample,
                                  const std::vector<CameraModel>& cameras) {
  TriangleMesh world = object.mesh;
  TransformMesh(world, sample.world_from_object);
  const Vertices normals = FaceNormals(world);
  int failures = 0;
  for (int64_t i = 0; i < sample.points.rows(); ++i) {
    const Eigen::Vector3d p = sample.points.row(i).cast<double>().transpose() + sample.cloud_mean;
    const Eigen::Vector3d eye = cameras[size_t(sample.camera_index[size_t(i)])].world_from_camera.translation();
    std::vector<double> distances(size_t(world.num_faces()));
    double best = 1e9;
    for (int64_t f = 0; f < world.num_faces(); ++f) {
      distances[size_t(f)] =
          PointTriangleDistance(p, world.vertices.row(world.faces(f, 0)), world.vertices.row(world.faces(f, 1)),
                                world.vertices.row(world.faces(f, 2)));
      best = std::min(best, distances[size_t(f)]);
    }
    bool facing = false;
    for (int64_t f = 0; f < world.num_faces(); ++f)
      if (distances[size_t(f)] <= best + 1e-6) facing = facing || normals.row(f).dot(eye - p) > 0;
    if (best > 1e-3 || !facing) ++failures;
  }
  EXPECT_EQ(failures, 0);
}

TEST(Render, CameraPlacementMatchesPyBullet) {
  // ngdf-facts 3: yaw 45, pitch -34, distance 0.9 puts the eye at target + (0.5276, -0.5276, 0.5033).
  const Eigen::Isometry3d camera = LookAtCamera(Eigen::Vector3d(1, 2, 3), 0.9, 45 * M_PI / 180, -34 * M_PI / 180);
  EXPECT_LT((camera.translation() - Eigen::Vector3d(1.5276, 1.4724, 3.5033)).norm(), 1e-4);
  // Looks at the target, image y points down (world up projects upward in the image).
  EXPECT_LT((camera.linear().col(2) - (Eigen::Vector3d(1, 2, 3) - camera.translation()).normalized()).norm(), 1e-12);
  EXPECT_LT(camera.linear().col(1).z(), 0.0);
  EXPECT_NEAR(camera.linear().determinant(), 1.0, 1e-12);
}

TEST(Render, PointsLieOnTheSurfaceFacingTheirCamera) {
  RenderOptions options;
  const auto cameras = options.Cameras();
  for (const auto& [name, mesh] :
       {std::pair<std::string, TriangleMesh>{"sphere", testing::SphereMesh(0.05)}, {"box", testing::BoxMesh(0.1)}}) {
    SCOPED_TRACE(name);
    const ObjectRecord object = MakeObject(mesh, name);
    for (int s = 0; s < 2; ++s) {
      const CloudSample sample = RenderCloudSample(object, options, cameras, SampleSeed(0, name, s));
      ASSERT_EQ(sample.points.rows(), 1500);
      EXPECT_LT(sample.points.cast<double>().colwise().mean().norm(), 1e-6);  // network frame: centred
      ExpectPointsOnVisibleSurface(object, sample, cameras);
      std::set<int> seen(sample.camera_index.begin(), sample.camera_index.end());
      EXPECT_EQ(seen.size(), 4u);  // every camera contributes
    }
  }
}

TEST(Render, AcronymMugPointsLieOnTheSurface) {
  const auto shared = testing::SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "shared data not found (set NGDF_SHARED_DATA)";
  TriangleMesh mesh = LoadMesh(shared / "acronym/meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj", 0.0002682458).mesh;
  const ObjectRecord mug = MakeObject(mesh, "mug");
  RenderOptions options;
  const CloudSample sample = RenderCloudSample(mug, options, options.Cameras(), SampleSeed(0, "mug", 0));
  ExpectPointsOnVisibleSurface(mug, sample, options.Cameras());
}

TEST(Render, FarthestPointSamplingMatchesBruteForce) {
  Random random(3);
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 300, k = 40;
    PointsF points(n, 3);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) points(i, d) = float(random.Uniform(-1, 1));
    const int32_t start = int32_t(random.UniformInt(n));
    // Brute force: each step, the point whose nearest chosen point is farthest.
    std::vector<int32_t> expected{start};
    while (int(expected.size()) < k) {
      float best = -1;
      int32_t best_index = -1;
      for (int i = 0; i < n; ++i) {
        float nearest = std::numeric_limits<float>::infinity();
        for (int32_t c : expected) {
          const float dx = points(i, 0) - points(c, 0), dy = points(i, 1) - points(c, 1),
                      dz = points(i, 2) - points(c, 2);
          nearest = std::min(nearest, dx * dx + dy * dy + dz * dz);
        }
        if (nearest > best) {
          best = nearest;
          best_index = i;
        }
      }
      expected.push_back(best_index);
    }
    EXPECT_EQ(FarthestPointSample(points, k, start), expected);
  }
}

TEST(Render, TooFewPointsIsRedrawnThenReported) {
  RenderOptions options;
  options.max_attempts = 3;
  const ObjectRecord tiny = MakeObject(testing::BoxMesh(0.004), "tiny");  // a few dozen pixels per view
  try {
    RenderCloudSample(tiny, options, options.Cameras(), 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("in 3 draws, fewer than stages.render.points = 1500"), std::string::npos)
        << e.what();
  }
  options.points = 20;
  EXPECT_EQ(RenderCloudSample(tiny, options, options.Cameras(), 1).points.rows(), 20);
}

TEST(Render, SensorEffectsDropAndPerturbPoints) {
  const ObjectRecord box = MakeObject(testing::BoxMesh(0.1), "box");
  RenderOptions clean, noisy;
  noisy.dropout = 0.5;
  noisy.depth_noise_m = 0.002;
  const CloudSample a = RenderCloudSample(box, clean, clean.Cameras(), 5);
  const CloudSample b = RenderCloudSample(box, noisy, noisy.Cameras(), 5);
  EXPECT_NEAR(double(b.merged_points) / a.merged_points, 0.5, 0.05);
  // Noise moves points off the faces: |x|, |y| or |z| = 0.05 no longer holds exactly.
  int off = 0;
  for (int64_t i = 0; i < b.points.rows(); ++i) {
    const Eigen::Vector3d p =
        b.world_from_object.inverse() * (b.points.row(i).cast<double>().transpose() + b.cloud_mean);
    off += std::abs(p.cwiseAbs().maxCoeff() - 0.05) > 2e-4;
  }
  EXPECT_GT(off, 500);
}

TEST(Render, TurnedRigAndScaledMeshPointsLieOnTheScaledSurfaceFacingTheTurnedCameras) {
  RenderOptions options;
  options.camera_rig = "uniform";
  options.object_scale_range = {0.7, 1.4};
  ASSERT_EQ(options.Check(), "");
  const auto cameras = options.Cameras();
  const ObjectRecord box = MakeObject(testing::BoxMesh(0.1), "box");
  for (int s = 0; s < 2; ++s) {
    const CloudSample sample = RenderCloudSample(box, options, cameras, SampleSeed(0, "box", s));
    ASSERT_TRUE(sample.Augmented());
    EXPECT_GE(sample.object_scale.minCoeff(), 0.7);
    EXPECT_LE(sample.object_scale.maxCoeff(), 1.4);
    EXPECT_GT((sample.object_scale - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff(), 1e-3);
    EXPECT_NEAR(sample.world_from_rig.determinant(), 1.0, 1e-12);
    // The object the cloud shows is the mesh scaled in its own frame; the cameras that saw it are
    // the options' turned by the rig about the object.
    ObjectRecord scaled = box;
    for (int64_t v = 0; v < scaled.mesh.vertices.rows(); ++v)
      scaled.mesh.vertices.row(v) = scaled.mesh.vertices.row(v).cwiseProduct(sample.object_scale.transpose());
    const Eigen::Vector3d position = sample.world_from_object.translation();
    const Eigen::Isometry3d rig = MakeIsometry(sample.world_from_rig, position - sample.world_from_rig * position);
    std::vector<CameraModel> turned = cameras;
    for (auto& camera : turned) camera.world_from_camera = rig * camera.world_from_camera;
    ExpectPointsOnVisibleSurface(scaled, sample, turned);
  }
  // The fixed rig and unit scale draw nothing extra: the same sample as without the options.
  RenderOptions plain;
  const CloudSample a = RenderCloudSample(box, plain, plain.Cameras(), 9);
  plain.object_scale_range = {1.0, 1.0};
  plain.camera_rig = "fixed";
  const CloudSample b = RenderCloudSample(box, plain, plain.Cameras(), 9);
  EXPECT_FALSE(b.Augmented());
  EXPECT_EQ(a.points, b.points);
  options.object_scale_range = {1.2, 1.1};
  EXPECT_NE(options.Check().find("object_scale_range"), std::string::npos);
  options.object_scale_range = {1.0, 1.0};
  options.camera_rig = "random";
  EXPECT_NE(options.Check().find("camera_rig"), std::string::npos);
}

TEST(Render, ViewsPerCloudSeesThroughARandomSubsetOfTheRig) {
  RenderOptions options;
  options.camera_rig = "uniform";
  options.points = 300;
  options.views_per_cloud = {1, 2};
  ASSERT_EQ(options.Check(), "");
  const auto cameras = options.Cameras();
  const ObjectRecord box = MakeObject(testing::BoxMesh(0.1), "box");
  std::set<size_t> counts;
  std::set<int> seen_any;
  for (int s = 0; s < 12; ++s) {
    const CloudSample sample = RenderCloudSample(box, options, cameras, SampleSeed(0, "box", s));
    const std::set<int> seen(sample.camera_index.begin(), sample.camera_index.end());
    EXPECT_GE(seen.size(), 1u);
    EXPECT_LE(seen.size(), 2u);
    counts.insert(seen.size());
    seen_any.insert(seen.begin(), seen.end());
    // The camera indices name the rig's cameras: each point faces the camera it names.
    const Eigen::Vector3d position = sample.world_from_object.translation();
    const Eigen::Isometry3d rig = MakeIsometry(sample.world_from_rig, position - sample.world_from_rig * position);
    std::vector<CameraModel> turned = cameras;
    for (auto& camera : turned) camera.world_from_camera = rig * camera.world_from_camera;
    if (s < 3) ExpectPointsOnVisibleSurface(box, sample, turned);
  }
  EXPECT_EQ(counts, (std::set<size_t>{1, 2}));  // both counts drawn over 12 samples
  EXPECT_GE(seen_any.size(), 3u);               // and more than one choice of cameras
  // [0, 0] (the default) sees through every camera, the samples of before the option.
  RenderOptions every;
  every.camera_rig = "uniform";
  every.points = 300;
  RenderOptions all = every;
  all.views_per_cloud = {0, 0};
  EXPECT_EQ(RenderCloudSample(box, every, cameras, 5).points, RenderCloudSample(box, all, cameras, 5).points);
  for (const std::vector<double>& bad : std::vector<std::vector<double>>{{2, 1}, {0, 2}, {1, 5}, {1.5, 2}, {1}}) {
    options.views_per_cloud = bad;
    EXPECT_NE(options.Check().find("views_per_cloud"), std::string::npos) << bad.size();
  }
}

TEST(Render, TheTurnedRigRemovesTheWorldFixedVisibilityCue) {
  // A sphere seen from above: the cloud's mean lies above its centre on every cloud. With the rig
  // turned at random, on about half of them.
  const ObjectRecord sphere = MakeObject(testing::SphereMesh(0.05), "sphere");
  CloudsRecord fixed, turned;
  RenderOptions options;
  options.points = 300;
  for (int s = 0; s < 40; ++s) fixed.samples.push_back(RenderCloudSample(sphere, options, options.Cameras(), s));
  options.camera_rig = "uniform";
  for (int s = 0; s < 40; ++s) turned.samples.push_back(RenderCloudSample(sphere, options, options.Cameras(), s));
  const VisibilityCue before = MeasureVisibilityCue(fixed), after = MeasureVisibilityCue(turned);
  EXPECT_EQ(before.fraction_up, 1.0);
  EXPECT_GT(before.mean_up_m, 0.005);
  EXPECT_GT(after.fraction_up, 0.25);
  EXPECT_LT(after.fraction_up, 0.75);
  EXPECT_LT(std::abs(after.mean_up_m), 0.5 * before.mean_up_m);
}

TEST(Render, CloudsFileKeepsTheAugmentationsAndFieldsRefuseScaledClouds) {
  ScratchDir dir("render_augmented_file");
  CloudsRecord record;
  record.object_id = "box";
  record.cameras = RenderOptions().Cameras();
  RenderOptions options;
  options.camera_rig = "uniform";
  options.object_scale_range = {0.8, 1.25};
  const ObjectRecord box = MakeObject(testing::BoxMesh(0.1), "box");
  record.samples.push_back(RenderCloudSample(box, options, record.cameras, 3));
  WriteCloudsFile(dir / "c.h5", record);
  const CloudsRecord back = ReadCloudsFile(dir / "c.h5");
  ASSERT_EQ(back.samples.size(), 1u);
  EXPECT_EQ(back.samples[0].object_scale, record.samples[0].object_scale);
  EXPECT_EQ(back.samples[0].world_from_rig, record.samples[0].world_from_rig);
  try {
    CheckUnscaledClouds(back, dir / "c.h5");
    FAIL() << "a scaled cloud was accepted for a field";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.h5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("object_scale_range"), std::string::npos) << e.what();
  }
  record.samples[0].object_scale = Eigen::Vector3d::Ones();
  EXPECT_NO_THROW(CheckUnscaledClouds(record, dir / "c.h5"));
}

TEST(Render, StageIsDeterministicAcrossThreadCounts) {
  SetLogLevel(LogLevel::kError);
  ScratchDir dir("render_stage");
  StageRegistry registry;
  RegisterBuiltinStages(registry);
  std::string bytes[2];
  for (int threads : {1, 2}) {
    std::ofstream(dir / "r.yaml") << "workdir: work\nthreads: " << threads
                                  << "\nobjects: {source: procedural, kinds: [bottle], segments: 16}\n"
                                     "stages:\n  ingest: {}\n  render: {clouds_per_object: 3, points: 500}\n";
    Pipeline pipeline(LoadRecipe(dir / "r.yaml"), registry);
    RunOptions force;
    force.force = true;
    ASSERT_TRUE(pipeline.Run(force).ok());
    bytes[threads - 1] = testing::FileBytes(dir / "work/render/procedural_bottle_000.h5");
  }
  EXPECT_FALSE(bytes[0].empty());
  EXPECT_TRUE(bytes[0] == bytes[1]) << "render output differs between 1 and 2 threads";
  const CloudsRecord record = ReadCloudsFile(dir / "work/render/procedural_bottle_000.h5");
  ASSERT_EQ(record.samples.size(), 3u);
  EXPECT_EQ(record.samples[2].points.rows(), 500);
  EXPECT_EQ(record.cameras.size(), 4u);
  // Different samples see the object in different orientations.
  EXPECT_GT(RotationAngle(record.samples[0].world_from_object.linear(), record.samples[1].world_from_object.linear()),
            0.01);
  SetLogLevel(LogLevel::kInfo);
}

}  // namespace
}  // namespace ngdf
