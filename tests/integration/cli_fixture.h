// The fixture of the `ngdf` binary's end-to-end tests: a scratch folder with eight fake ACRONYM
// mugs and a one-stage recipe, the binary run as a user would, and readers of what a run leaves
// behind (the status table, manifests, the files' write times) so that the tests check files
// and exit codes rather than log wording.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/strings.h"
#include "tests/test_util.h"

namespace ngdf::testing {

// One stage's row of `ngdf status`: its state and item counts.
struct StatusRow {
  std::string state;  // fresh, incomplete, stale or missing ("" when the stage is not listed)
  int done = -1, failed = -1, total = -1;
};

inline StatusRow StageRow(const std::string& status, const std::string& stage) {
  StatusRow row;
  for (const std::string& line : Split(status, '\n')) {
    std::istringstream words(line);
    std::string name, done_word, failed_word, of_word;
    if (!(words >> name) || name != stage) continue;
    words >> row.state >> row.done >> done_word >> row.failed >> failed_word >> of_word >> row.total;
    if (done_word != "done" || failed_word != "failed" || of_word != "of") return {};
    return row;
  }
  return row;
}

// A stage's manifest.json.
inline nlohmann::json ReadManifestJson(const std::filesystem::path& stage_dir) {
  return nlohmann::json::parse(FileBytes(stage_dir / "manifest.json"));
}

// The write time of every .h5 file of a folder, by name: an item a run skipped keeps its time.
inline std::map<std::string, std::filesystem::file_time_type> WriteTimes(const std::filesystem::path& dir) {
  std::map<std::string, std::filesystem::file_time_type> times;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".h5") times[e.path().filename().string()] = e.last_write_time();
  return times;
}

// How many files of `before` kept their write time in `after`.
inline int Unchanged(const std::map<std::string, std::filesystem::file_time_type>& before,
                     const std::map<std::string, std::filesystem::file_time_type>& after) {
  int same = 0;
  for (const auto& [name, time] : before) same += after.count(name) && after.at(name) == time;
  return same;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 8; ++i) {
      const std::string id = "fake" + std::to_string(i);
      WriteFakeAcronymObject(dir_ / "acronym", {"Mug_" + id + "_0.001", "meshes/Mug/" + id + ".obj", 0.001, 40});
    }
    std::ofstream(dir_ / "r.yaml") << "workdir: work\nthreads: 1\nobjects: {source: acronym, root: acronym}\n"
                                      "stages:\n  ingest: {}\n";
  }
  int Ngdf(const std::string& args, std::string* output = nullptr, const std::string& env = "") {
    return RunCommand(env + " " + NgdfBinary().string() + " " + args, output);
  }
  std::string Recipe() const { return (dir_ / "r.yaml").string(); }
  std::vector<std::filesystem::path> Outputs(const std::filesystem::path& stage_dir) {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(stage_dir))
      if (e.path().extension() == ".h5") files.push_back(e.path().filename());
    std::sort(files.begin(), files.end());
    return files;
  }

  ScratchDir dir_{"cli"};
};

}  // namespace ngdf::testing
