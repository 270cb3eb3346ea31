// Fuzz target: a recipe file, read as `ngdf run` reads it: LoadRecipe (YAML, top-level keys,
// `base:` composition, overrides), then every stage configured from its section (each option
// through its Visit list: types, ranges, finiteness, enum names) and fingerprinted.
// Input: the first byte chooses whether the rest is the whole recipe (even) or `--set` lines
// applied over recipes/demo.yaml's content (odd).
#include "pipeline/recipe.h"
#include "pipeline/runner.h"
#include "pipeline/stage.h"
#include "stages/register.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

const char* kBaseRecipe =
    "name: fuzz\nworkdir: work\nseed: 0\nthreads: 1\nobjects:\n  source: procedural\n  kinds: [mug]\n  count: 1\n"
    "stages:\n  ingest: {}\n  sample_grasps: {}\n  relabel: {}\n  filter: {}\n  render: {}\n  queries: {}\n"
    "  occupancy: {}\n  pretrain: {}\n  embed: {}\n  train: {}\n  export: {}\n  levelset: {}\n  plan: {}\n";

void Configure(const ngdf::Recipe& recipe) {
  static const ngdf::StageRegistry* registry = [] {
    auto* r = new ngdf::StageRegistry;
    ngdf::RegisterBuiltinStages(*r);
    return r;
  }();
  const ngdf::Pipeline pipeline(recipe, *registry);
  for (const auto& name : pipeline.stage_names()) (void)pipeline.Fingerprint(name);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  ngdf::fuzz::ByteReader in(data, size);
  const bool overrides = in.Byte() & 1;
  const std::string rest = in.Rest();
  ngdf::fuzz::ExpectOnlyNgdfErrors("recipe", [&] {
    ngdf::RecipeOverrides set;
    std::string text = rest;
    if (overrides) {
      text = kBaseRecipe;
      size_t begin = 0;
      while (begin <= rest.size() && set.set.size() < 16) {
        const size_t end = std::min(rest.find('\n', begin), rest.size());
        if (end > begin) set.set.push_back(rest.substr(begin, end - begin));
        begin = end + 1;
      }
    }
    const auto file =
        ngdf::fuzz::WriteScratch("recipe.yaml", reinterpret_cast<const uint8_t*>(text.data()), text.size());
    Configure(ngdf::LoadRecipe(file, set));
  });
  return 0;
}
