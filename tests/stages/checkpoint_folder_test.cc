// The checkpoint folder that train and pretrain resume from (issue 24, 11): a truncated newest
// checkpoint falls back to the older valid one instead of step 0, --force resumes from none,
// and a user's files in the folder survive a fresh start.
#include "stages/checkpoint_folder.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

void WriteCheckpoint(CheckpointFolder& folder, int64_t step) {
  folder.Commit(step, [&](const std::filesystem::path& temporary) {
    std::ofstream(temporary) << "step " << step << " complete";
  });
}

// What a restore does with a file: reads it whole or throws, as ReadCheckpoint does.
bool Restore(const std::filesystem::path& path, std::string* taken) {
  const std::string text = ReadFileToString(path);
  if (text.find("complete") == std::string::npos) throw Error(path.string() + ": truncated");
  *taken = text;
  return true;
}

TEST(CheckpointFolder, ATruncatedNewestCheckpointFallsBackToTheOlderOne) {
  SetLogLevel(LogLevel::kError);
  testing::ScratchDir dir("checkpoints");
  {
    CheckpointFolder folder(dir.path(), 3);
    WriteCheckpoint(folder, 10);
    WriteCheckpoint(folder, 20);
  }
  std::ofstream(dir / "checkpoints" / "step_000000020.h5", std::ios::trunc) << "step 20 cut";
  CheckpointFolder folder(dir.path(), 3);
  ASSERT_EQ(folder.NewestFirst().size(), 2u);
  std::string taken;
  const auto path = ResumeFromNewest(folder, "test", false, [&](const auto& p) { return Restore(p, &taken); });
  EXPECT_EQ(path.filename(), "step_000000010.h5");
  EXPECT_EQ(taken, "step 10 complete");
  // --force: none is tried.
  bool tried = false;
  EXPECT_TRUE(ResumeFromNewest(folder, "test", true, [&](const auto&) { return tried = true; }).empty());
  EXPECT_FALSE(tried);
  SetLogLevel(LogLevel::kInfo);
}

TEST(CheckpointFolder, AFreshStartKeepsTheUsersFiles) {
  testing::ScratchDir dir("checkpoints_user");
  std::filesystem::create_directories(dir / "checkpoints");
  std::ofstream(dir / "checkpoints" / "my_ckpt.pt") << "mine";
  std::ofstream(dir / "checkpoints" / "my_model.h5") << "mine too";
  CheckpointFolder folder(dir.path(), 1);
  WriteCheckpoint(folder, 5);
  WriteCheckpoint(folder, 6);  // prunes step 5, and only step 5
  folder.Clear();
  EXPECT_TRUE(std::filesystem::exists(dir / "checkpoints" / "my_ckpt.pt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "checkpoints" / "my_model.h5"));
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoints" / "step_000000006.h5"));
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoints" / "latest"));
}

}  // namespace
}  // namespace ngdf
