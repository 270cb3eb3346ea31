#include "trainer/data_parallel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "core/random.h"

namespace ngdf {
namespace {

TEST(MicroBatchPlanTest, RanksHoldContiguousLeavesThatCoverTheBatch) {
  for (int64_t leaves : {1, 2, 3, 7, 8, 16}) {
    for (int ranks = 1; ranks <= leaves; ++ranks) {
      const MicroBatchPlan plan{53, leaves, ranks};
      ASSERT_EQ(plan.Check(), "");
      EXPECT_EQ(plan.RankRowBegin(0), 0);
      EXPECT_EQ(plan.RankRowBegin(ranks), 53);
      for (int r = 0; r < ranks; ++r) {
        EXPECT_GT(plan.FirstLeaf(r + 1), plan.FirstLeaf(r)) << leaves << " leaves, " << ranks << " ranks";
        for (int64_t leaf = plan.FirstLeaf(r); leaf < plan.FirstLeaf(r + 1); ++leaf) EXPECT_EQ(plan.Owner(leaf), r);
      }
    }
  }
  EXPECT_NE(MicroBatchPlan({16, 2, 3}).Check().find("micro_batches >= 3"), std::string::npos);
  EXPECT_NE(MicroBatchPlan({16, 17, 1}).Check().find("micro_batches must be in 1..batch_size"), std::string::npos);
}

// Values over many magnitudes, so that float addition in another order gives other bytes.
std::vector<std::vector<float>> LeafValues(int64_t leaves, int64_t count) {
  Random random(11);
  std::vector<std::vector<float>> values(leaves, std::vector<float>(count));
  for (auto& leaf : values)
    for (float& v : leaf) v = static_cast<float>(random.Uniform(-1, 1) * std::pow(10.0, random.Uniform(-6, 6)));
  return values;
}

// The reduction over `ranks` in-process ranks, one thread each; returns rank 0's total.
std::vector<float> ReduceOver(int ranks, const MicroBatchPlan& plan_of_one, std::vector<std::vector<float>> values) {
  MicroBatchPlan plan = plan_of_one;
  plan.ranks = ranks;
  InProcessGroup group(ranks);
  const int64_t count = static_cast<int64_t>(values[0].size());
  auto run = [&](int rank) {
    std::vector<float*> leaves;
    for (int64_t leaf = plan.FirstLeaf(rank); leaf < plan.FirstLeaf(rank + 1); ++leaf)
      leaves.push_back(values[leaf].data());
    std::vector<float> scratch;
    TreeReduce(group.Rank(rank), plan, leaves, count, &scratch);
  };
  std::vector<std::thread> threads;
  for (int r = 1; r < ranks; ++r) threads.emplace_back(run, r);
  run(0);
  for (auto& thread : threads) thread.join();
  return values[0];
}

TEST(TreeReduceTest, TheSumIsTheSameBytesForEveryRankCount) {
  for (int64_t leaves : {1, 2, 5, 8}) {
    const MicroBatchPlan plan{64, leaves, 1};
    const auto values = LeafValues(leaves, 257);
    const std::vector<float> one = ReduceOver(1, plan, values);
    for (int ranks = 2; ranks <= leaves; ++ranks)
      EXPECT_EQ(ReduceOver(ranks, plan, values), one) << leaves << " leaves over " << ranks << " ranks";
    // And it is the sum: within float rounding of the sum in double.
    for (size_t i = 0; i < one.size(); ++i) {
      double sum = 0, magnitude = 0;
      for (const auto& leaf : values) sum += leaf[i], magnitude += std::abs(leaf[i]);
      EXPECT_NEAR(one[i], sum, 1e-6 * magnitude + 1e-30) << "element " << i;
    }
  }
}

}  // namespace
}  // namespace ngdf
