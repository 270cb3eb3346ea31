#include "stages/queries/queries.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "core/log.h"
#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/nearest_grasp.h"
#include "pipeline/runner.h"
#include "rendering/cloud_render.h"
#include "stages/register.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::ScratchDir;

ObjectRecord ObjectWithGrasps(int grasps, uint64_t seed) {
  ObjectRecord object;
  object.object_id = "Test_object_" + std::to_string(seed);
  Random random(seed);
  for (int g = 0; g < grasps; ++g) {
    object.object_from_grasp.push_back(MakeIsometry(UniformRotation(random), UniformInBall(random, 0.12)));
    object.source_labels.push_back(g % 3 == 0 ? 0 : 1);
  }
  // A pair of half-turn twins: the symmetric search must treat them as one grasp.
  Eigen::Isometry3d twin = object.object_from_grasp[1];
  twin.linear() = twin.linear() * RotationZ(M_PI);
  object.object_from_grasp.push_back(twin);
  object.source_labels.push_back(1);
  return object;
}

// Brute force in double: for each grasp in order, min(direct, half turn) with a strict <.
NearestGrasp BruteForce(const Eigen::Isometry3d& query, const std::vector<Eigen::Isometry3d>& positives,
                        bool symmetric) {
  NearestGrasp best;
  double best_mean = 1e30;
  for (size_t g = 0; g < positives.size(); ++g) {
    bool flipped = false;
    const ControlDistances d = symmetric ? SymmetricControlPointDistances(query, positives[g], &flipped)
                                         : ControlPointDistances(query, positives[g]);
    if (d.mean() < best_mean) {
      best_mean = d.mean();
      best.index = int32_t(g);
      best.flipped = flipped;
      best.distances = d;
    }
  }
  return best;
}

TEST(Queries, LabelsEqualABruteForceReference) {
  const ObjectRecord object = ObjectWithGrasps(300, 1);
  ThreadPool pool(2);
  for (bool symmetric : {false, true}) {
    SCOPED_TRACE(symmetric ? "symmetric" : "plain");
    QueriesOptions options;
    options.count = 10000;
    options.symmetric = symmetric;
    options.near_fraction = 0.3;  // many queries right next to positives, where ties are close
    const QueriesRecord r = MakeQueries(object, object.source_labels, options, 7, &pool);
    ASSERT_EQ(r.rows(), 10000 + int64_t(r.positives.size()));
    int mismatched = 0;
    double worst = 0;
    for (int64_t i = 0; i < 10000; ++i) {
      const NearestGrasp expected = BruteForce(r.Pose(i), r.positives, symmetric);
      mismatched += expected.index != r.nearest[size_t(i)] || expected.flipped != bool(r.flipped[size_t(i)]);
      for (int k = 0; k < 6; ++k)
        worst = std::max(worst, std::abs(expected.distances[k] - r.distances[size_t(6 * i + k)]));
    }
    EXPECT_EQ(mismatched, 0);
    EXPECT_LT(worst, 1e-6);
  }
}

TEST(Queries, PositivesAreZeroDistanceRowsAndSplitIsExact) {
  const ObjectRecord object = ObjectWithGrasps(30, 2);
  QueriesOptions options;
  options.count = 2000;
  options.validation_fraction = 0.05;
  const QueriesRecord r = MakeQueries(object, object.source_labels, options, 0, nullptr);
  std::vector<int32_t> expected_sources;
  SelectPositives(object, object.source_labels, &expected_sources);
  EXPECT_EQ(r.positive_source_index, expected_sources);
  int64_t positives = 0, validation = 0;
  for (int64_t i = 0; i < r.rows(); ++i) {
    validation += r.validation[size_t(i)];
    if (!r.is_positive[size_t(i)]) continue;
    ++positives;
    EXPECT_EQ(r.nearest[size_t(i)], int32_t(i - options.count));
    for (int k = 0; k < 6; ++k) EXPECT_EQ(r.distances[size_t(6 * i + k)], 0.0f);
  }
  EXPECT_EQ(positives, int64_t(r.positives.size()));
  EXPECT_EQ(validation, std::llround(0.05 * double(r.rows())));
  // Positions fill the 0.5 m ball; the histogram counts every drawn query.
  double farthest = 0;
  for (int64_t i = 0; i < options.count; ++i)
    farthest = std::max(farthest, double(Eigen::Vector3f(r.positions[size_t(3 * i)], r.positions[size_t(3 * i + 1)],
                                                         r.positions[size_t(3 * i + 2)])
                                             .norm()));
  EXPECT_LE(farthest, 0.5 + 1e-6);
  EXPECT_GT(farthest, 0.45);
  int64_t counted = 0;
  for (int64_t c : r.histogram_counts) counted += c;
  EXPECT_EQ(counted, options.count);
}

TEST(Queries, SameSeedSameBytesForAnyThreadCount) {
  SetLogLevel(LogLevel::kError);
  ScratchDir dir("queries_stage");
  testing::WriteFakeAcronymObject(dir / "acronym", {"Mug_q_0.001", "meshes/Mug/q.obj", 0.001, 40});
  StageRegistry registry;
  RegisterBuiltinStages(registry);
  std::string bytes[2];
  for (int threads : {1, 2}) {
    std::ofstream(dir / "r.yaml") << "workdir: work\nthreads: " << threads
                                  << "\nobjects: {source: acronym, root: acronym}\n"
                                     "stages:\n  ingest: {}\n  queries: {count: 9000}\n";
    Pipeline pipeline(LoadRecipe(dir / "r.yaml"), registry);
    RunOptions force;
    force.force = true;
    ASSERT_TRUE(pipeline.Run(force).ok());
    bytes[threads - 1] = testing::FileBytes(dir / "work/queries/Mug_q_0.001.h5");
  }
  EXPECT_FALSE(bytes[0].empty());
  EXPECT_TRUE(bytes[0] == bytes[1]) << "queries differ between 1 and 2 threads";
  const QueriesRecord r = ReadQueriesFile(dir / "work/queries/Mug_q_0.001.h5");
  EXPECT_EQ(r.rows(), 9000 + 20);  // the fake object's FleX labels alternate: 20 positives
  SetLogLevel(LogLevel::kInfo);
}

TEST(Queries, ObjectWithoutPositivesFailsClearly) {
  ObjectRecord object;
  object.object_id = "Empty";
  object.object_from_grasp = {Eigen::Isometry3d::Identity()};
  object.source_labels = {0};
  try {
    MakeQueries(object, object.source_labels, QueriesOptions{}, 0, nullptr);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("Empty: no positive grasps"), std::string::npos);
  }
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

// Issue 24, 8: counts that could never fit are refused when the recipe is read, with the size
// they would take, instead of failing object by object later.
TEST(Queries, CountsBeyondTheBoundNameTheirSize) {
  QueriesOptions queries;
  queries.count = 1'000'000'000;
  EXPECT_NE(queries.Check().find("about 42 GB of queries per object"), std::string::npos) << queries.Check();
  queries.count = 1'000'000;
  EXPECT_EQ(queries.Check(), "");
  RenderOptions render;
  render.clouds_per_object = 100'000;
  render.points = 100'000;
  EXPECT_NE(render.Check().find("GB per object"), std::string::npos) << render.Check();
}

}  // namespace
}  // namespace ngdf
