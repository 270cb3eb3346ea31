#include "pipeline/options.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "pipeline/recipe.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::ScratchDir;

struct SampleOptions {
  int count = 3;
  double radius_m = 0.5;
  bool symmetric = true;
  std::string mode = "fast";
  std::vector<std::string> names{"a"};
  PathOption root;
  std::vector<PathOption> models;
  template <class V>
  void Visit(V& v) {
    v("count", count, "how many");
    v("radius_m", radius_m, "radius");
    v("symmetric", symmetric, "flag");
    v("mode", mode, "mode");
    v("names", names, "names");
    v("root", root, "a folder");
    v("models", models, "files");
  }
  std::string Check() const { return count < 0 ? "'count' must be >= 0" : ""; }
};

std::string ErrorOf(const std::string& yaml, const PathContext& paths = {}) {
  SampleOptions options;
  try {
    ReadOptions(YAML::Load(yaml), "stages.sample", paths, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// What loading `file` and reading its stage "s" throws, or "no error".
std::string RecipeErrorOf(const std::filesystem::path& file) {
  try {
    ReadStageSection<SampleOptions>(LoadRecipe(file), "s");
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

TEST(Options, ReadsEveryTypeAndKeepsDefaults) {
  PathContext paths{"/recipes", {}, {}, {}};
  SampleOptions options;
  ReadOptions(YAML::Load("{count: 7, symmetric: false, names: [x, y], root: ../data}"), "stages.sample", paths,
              options);
  EXPECT_EQ(options.count, 7);
  EXPECT_EQ(options.radius_m, 0.5);
  EXPECT_FALSE(options.symmetric);
  EXPECT_EQ(options.names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(options.root.path, "/data");  // relative to the recipe's folder
  const nlohmann::json json = OptionsToJson(options);
  EXPECT_EQ(json["count"], 7);
  EXPECT_EQ(json["mode"], "fast");
  EXPECT_EQ(json["root"], "/data");
}

// Each path of a list resolves as a single path option does: against the recipe's folder, the
// base recipe that set it, or the working directory for --set; a bare string is a one-path list.
TEST(Options, PathListsResolveEachPath) {
  ScratchDir dir("recipe_path_list");
  std::filesystem::create_directories(dir / "shared");
  std::ofstream(dir / "shared" / "base.yaml") << "stages: {s: {models: [a.h5, /abs/b.h5]}}\n";
  std::ofstream(dir / "r.yaml") << "base: shared/base.yaml\nstages: {t: {models: ../c.h5}}\n";
  const Recipe recipe = LoadRecipe(dir / "r.yaml");
  SampleOptions s, t;
  ReadOptions(recipe.stage_sections.at("s"), "stages.s", recipe.paths, s);
  ReadOptions(recipe.stage_sections.at("t"), "stages.t", recipe.paths, t);
  ASSERT_EQ(s.models.size(), 2u);
  EXPECT_EQ(s.models[0].path, (dir.path() / "shared" / "a.h5").lexically_normal().string());
  EXPECT_EQ(s.models[1].path, "/abs/b.h5");
  EXPECT_EQ(PathStrings(t.models), std::vector<std::string>{(dir.path().parent_path() / "c.h5").string()});
  EXPECT_EQ(OptionsToJson(s)["models"], nlohmann::json::array({s.models[0].path, "/abs/b.h5"}));
  RecipeOverrides overrides;
  overrides.set = {"stages.t.models=[d.h5]"};
  ReadOptions(LoadRecipe(dir / "r.yaml", overrides).stage_sections.at("t"), "stages.t",
              LoadRecipe(dir / "r.yaml", overrides).paths, t);
  EXPECT_EQ(PathStrings(t.models),
            std::vector<std::string>{(std::filesystem::current_path() / "d.h5").lexically_normal().string()});
  EXPECT_NE(ErrorOf("{models: [a, '']}").find("'stages.sample.models' holds an empty path"), std::string::npos);
}

TEST(Options, UnknownKeyNamesTheNearestValidKey) {
  const std::string error = ErrorOf("{radius: 0.3}");
  EXPECT_NE(error.find("unknown key 'stages.sample.radius'"), std::string::npos) << error;
  EXPECT_NE(error.find("did you mean 'stages.sample.radius_m'"), std::string::npos) << error;
}

TEST(Options, WrongTypeNamesTheKeyAndTheType) {
  const std::string error = ErrorOf("{count: many}");
  EXPECT_NE(error.find("'stages.sample.count' must be an integer"), std::string::npos) << error;
  EXPECT_NE(ErrorOf("{symmetric: 3}").find("true or false"), std::string::npos);
  EXPECT_NE(ErrorOf("{names: {a: 1}}").find("list of strings"), std::string::npos);
}

// NaN passes every comparison of a Check() (x < 0 and x > 1 are both false), so the reader
// refuses non-finite numbers for every floating option at once.
TEST(Options, NonFiniteNumbersNameTheKey) {
  for (const char* yaml : {"{radius_m: .nan}", "{radius_m: .inf}", "{radius_m: -.inf}"}) {
    const std::string error = ErrorOf(yaml);
    EXPECT_NE(error.find("'stages.sample.radius_m' must be a finite number"), std::string::npos)
        << yaml << ": " << error;
  }
  EXPECT_EQ(ErrorOf("{radius_m: 1e300}"), "");
}

// Issue 24, 7: option strings become JSON (fingerprints, manifests), so they must be UTF-8.
TEST(Options, StringsThatAreNotUtf8NameTheKey) {
  const std::string error = ErrorOf(std::string("{mode: a\xff") + "b}");
  EXPECT_NE(error.find("'stages.sample.mode' is not valid UTF-8: 'a\\xFFb'"), std::string::npos) << error;
  EXPECT_NE(ErrorOf(std::string("{names: [x, \xfe]}")).find("'stages.sample.names' is not valid UTF-8"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("{mode: caf\xc3\xa9}"), "");  // UTF-8 is fine
}

TEST(Options, CheckNamesTheConstraint) {
  const std::string error = ErrorOf("{count: -1}");
  EXPECT_NE(error.find("stages.sample: 'count' must be >= 0"), std::string::npos) << error;
}

TEST(Recipe, LoadsTopLevelAndAppliesOverrides) {
  ScratchDir dir("recipe");
  std::ofstream(dir / "r.yaml") << "workdir: out\nseed: 3\nobjects: {source: procedural}\n"
                                   "stages:\n  ingest: {max_grasps: 5}\n  relabel: {}\n";
  RecipeOverrides overrides;
  overrides.set = {"seed=9", "stages.ingest.max_grasps=7", "objects.kinds=[mug]", "stages.new.key=1"};
  const Recipe recipe = LoadRecipe(dir / "r.yaml", overrides);
  EXPECT_EQ(recipe.seed, 9u);
  EXPECT_EQ(recipe.workdir, dir / "out");
  EXPECT_EQ(recipe.stage_sections.at("ingest")["max_grasps"].as<int>(), 7);
  EXPECT_EQ(recipe.objects["kinds"][0].as<std::string>(), "mug");
  EXPECT_EQ(recipe.stage_order, (std::vector<std::string>{"ingest", "relabel", "new"}));
  EXPECT_TRUE(recipe.paths.command_line_keys.count("stages.ingest.max_grasps"));
}

// Issue 24, 6: a thread count the pool could never start is refused before any thread starts.
TEST(Recipe, ThreadCountsAreBounded) {
  ScratchDir dir("recipe_threads");
  std::ofstream(dir / "r.yaml") << "threads: 10000\nstages: {}\n";
  try {
    LoadRecipe(dir / "r.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'threads' must be in [0, 1024]"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "ok.yaml") << "threads: 2\nstages: {}\n";
  RecipeOverrides overrides;
  overrides.threads = 10000;
  EXPECT_THROW(LoadRecipe(dir / "ok.yaml", overrides), InputError);
}

// Issue 24, 12: a key given twice (a stage listed twice ran twice) names the key and its line.
TEST(Recipe, DuplicateKeysNameTheKey) {
  ScratchDir dir("recipe_duplicates");
  std::ofstream(dir / "r.yaml") << "stages:\n  relabel: {}\n  filter: {}\n  relabel: {finger_force_n: 100}\n";
  try {
    LoadRecipe(dir / "r.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'stages.relabel' appears twice (line 4)"), std::string::npos) << e.what();
  }
}

TEST(Recipe, RejectsMisspelledTopLevelKeys) {
  ScratchDir dir("recipe_bad");
  std::ofstream(dir / "r.yaml") << "workdir: out\nsead: 3\nstages: {ingest: {}}\n";
  try {
    LoadRecipe(dir / "r.yaml");
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("r.yaml"), std::string::npos);
    EXPECT_NE(what.find("unknown key 'sead'; did you mean 'seed'?"), std::string::npos) << what;
  }
  std::ofstream(dir / "t.yaml") << "threads: -2\nstages: {ingest: {}}\n";
  EXPECT_THROW(LoadRecipe(dir / "t.yaml"), InputError);
  std::ofstream(dir / "y.yaml") << "stages: [unclosed\n";
  EXPECT_THROW(LoadRecipe(dir / "y.yaml"), InputError);
  EXPECT_THROW(LoadRecipe(dir / "absent.yaml"), InputError);
}

TEST(Recipe, CommandLinePathsResolveAgainstTheWorkingDirectory) {
  ScratchDir dir("recipe_paths");
  std::ofstream(dir / "r.yaml") << "stages: {s: {root: from_recipe}}\n";
  RecipeOverrides overrides;
  overrides.set = {"stages.s.root=from_cli"};
  const Recipe recipe = LoadRecipe(dir / "r.yaml", overrides);
  SampleOptions options;
  ReadOptions(recipe.stage_sections.at("s"), "stages.s", recipe.paths, options);
  EXPECT_EQ(options.root.path, (std::filesystem::current_path() / "from_cli").lexically_normal().string());
}

TEST(Recipe, BaseRecipesMergeUnderTheFileAndKeepTheirPathsRelativeToThemselves) {
  ScratchDir dir("recipe_base");
  std::filesystem::create_directories(dir / "shared");
  std::ofstream(dir / "shared" / "grand.yaml") << "seed: 5\nthreads: 1\nstages: {s: {count: 1, radius_m: 0.25}}\n";
  std::ofstream(dir / "shared" / "base.yaml")
      << "base: grand.yaml\nseed: 7\nstages:\n  s: {count: 2, names: [x, y], root: data}\n  t: {count: 9}\n";
  std::ofstream(dir / "r.yaml") << "base: shared/base.yaml\nstages:\n  s: {names: [z]}\n";
  const Recipe recipe = LoadRecipe(dir / "r.yaml");
  EXPECT_EQ(recipe.seed, 7u);    // the nearer base wins over its own base
  EXPECT_EQ(recipe.threads, 1);  // kept from the farthest base
  ASSERT_EQ(recipe.bases.size(), 2u);
  EXPECT_EQ(recipe.bases[0].filename(), "base.yaml");
  EXPECT_EQ(recipe.bases[1].filename(), "grand.yaml");
  SampleOptions s, t;
  ReadOptions(recipe.stage_sections.at("s"), "stages.s", recipe.paths, s);
  ReadOptions(recipe.stage_sections.at("t"), "stages.t", recipe.paths, t);
  EXPECT_EQ(s.count, 2);                              // base over grand
  EXPECT_EQ(s.radius_m, 0.25);                        // grand, untouched by the others
  EXPECT_EQ(s.names, std::vector<std::string>{"z"});  // a list is replaced, not appended
  EXPECT_EQ(s.root.path, (dir.path() / "shared" / "data").lexically_normal().string());  // relative to base.yaml
  EXPECT_EQ(t.count, 9);
  // `t: false` leaves the base's stage out.
  std::ofstream(dir / "without.yaml") << "base: shared/base.yaml\nstages: {t: false}\n";
  EXPECT_EQ(LoadRecipe(dir / "without.yaml").stage_order, std::vector<std::string>{"s"});
  EXPECT_EQ(LoadRecipe(dir / "without.yaml").stage_sections.count("t"), 0u);
  // The recipe's own path keys resolve against the recipe.
  std::ofstream(dir / "own.yaml") << "base: shared/base.yaml\nstages: {s: {root: mine}}\n";
  ReadOptions(LoadRecipe(dir / "own.yaml").stage_sections.at("s"), "stages.s", LoadRecipe(dir / "own.yaml").paths, s);
  EXPECT_EQ(s.root.path, (dir.path() / "mine").lexically_normal().string());
}

TEST(Recipe, BadBasesNameTheFile) {
  ScratchDir dir("recipe_bad_base");
  std::ofstream(dir / "missing.yaml") << "base: nowhere.yaml\nstages: {}\n";
  std::ofstream(dir / "a.yaml") << "base: b.yaml\nstages: {}\n";
  std::ofstream(dir / "b.yaml") << "base: a.yaml\nstages: {}\n";
  std::ofstream(dir / "list.yaml") << "base: [a.yaml]\nstages: {}\n";
  auto message = [&](const char* name) { return RecipeErrorOf(dir / name); };
  EXPECT_NE(message("missing.yaml").find("nowhere.yaml does not exist"), std::string::npos) << message("missing.yaml");
  EXPECT_NE(message("a.yaml").find("is a cycle"), std::string::npos) << message("a.yaml");
  EXPECT_NE(message("list.yaml").find("'base' must be the path of another recipe file"), std::string::npos);
}

TEST(Recipe, UpstreamPathsAndObjectsResolveInTheUpstreamRecipe) {
  namespace fs = std::filesystem;
  ScratchDir dir("recipe_upstream");
  fs::create_directories(dir / "table1");
  fs::create_directories(dir / "table2");
  std::ofstream(dir / "table1" / "base.yaml") << "objects: {root: ../data}\nstages: {}\n";
  std::ofstream(dir / "table1" / "mug.yaml")
      << "base: base.yaml\nworkdir: ../work/table1_mug\nobjects: {include: [Mug_1]}\nstages: {}\n";
  std::ofstream(dir / "table2" / "mug.yaml")
      << "upstream: ../table1/mug.yaml\nworkdir: ../work/table2_mug\n"
         "objects: upstream\nstages: {s: {models: ['{upstream}/export/m.h5']}}\n";
  const Recipe recipe = LoadRecipe(dir / "table2" / "mug.yaml");
  EXPECT_EQ(recipe.upstream, (dir.path() / "table1" / "mug.yaml").lexically_normal());
  EXPECT_EQ(recipe.paths.upstream_workdir, (dir.path() / "work" / "table1_mug").lexically_normal());
  SampleOptions s;
  ReadOptions(recipe.stage_sections.at("s"), "stages.s", recipe.paths, s);
  ASSERT_EQ(s.models.size(), 1u);
  EXPECT_EQ(s.models[0].path, (dir.path() / "work" / "table1_mug" / "export" / "m.h5").lexically_normal().string());
  // The upstream's objects, their paths relative to the file that wrote them (table1/base.yaml).
  ASSERT_TRUE(recipe.objects.IsMap());
  EXPECT_EQ(recipe.objects["include"][0].as<std::string>(), "Mug_1");
  SampleOptions objects;
  objects.names.clear();
  YAML::Node only_root;
  only_root["root"] = recipe.objects["root"];
  ReadOptions(only_root, "objects", recipe.paths, objects);
  EXPECT_EQ(objects.root.path, (dir.path() / "data").lexically_normal().string());
  // --workdir-root keeps each workdir's folder name, the upstream's included.
  RecipeOverrides overrides;
  overrides.workdir_root = (dir / "elsewhere").string();
  const Recipe moved = LoadRecipe(dir / "table2" / "mug.yaml", overrides);
  EXPECT_EQ(moved.workdir, (dir.path() / "elsewhere" / "table2_mug").lexically_normal());
  EXPECT_EQ(moved.paths.upstream_workdir, (dir.path() / "elsewhere" / "table1_mug").lexically_normal());
}

TEST(Recipe, BadUpstreamsNameTheFileOrTheKey) {
  ScratchDir dir("recipe_bad_upstream");
  std::ofstream(dir / "missing.yaml") << "upstream: nowhere.yaml\nstages: {}\n";
  std::ofstream(dir / "a.yaml") << "upstream: b.yaml\nstages: {}\n";
  std::ofstream(dir / "b.yaml") << "upstream: a.yaml\nstages: {}\n";
  std::ofstream(dir / "list.yaml") << "upstream: [a.yaml]\nstages: {}\n";
  std::ofstream(dir / "none.yaml") << "stages: {s: {root: '{upstream}/x'}}\n";
  auto message = [&](const char* name) { return RecipeErrorOf(dir / name); };
  EXPECT_NE(
      message("missing.yaml").find("upstream recipe " + (dir.path() / "nowhere.yaml").string() + " does not exist"),
      std::string::npos)
      << message("missing.yaml");
  EXPECT_NE(message("a.yaml").find("is a cycle"), std::string::npos) << message("a.yaml");
  EXPECT_NE(message("list.yaml").find("'upstream' must be the path of the recipe"), std::string::npos);
  EXPECT_NE(message("none.yaml").find("'stages.s.root' names {upstream} but the recipe has no 'upstream:'"),
            std::string::npos)
      << message("none.yaml");
}

}  // namespace
}  // namespace ngdf
