#include "pipeline/stage.h"

#include "core/error.h"
#include "core/hash.h"
#include "core/strings.h"
#include "pipeline/manifest.h"

namespace ngdf {

std::filesystem::path StageContext::StageDir(const std::string& stage) const {
  NGDF_CHECK(readable == nullptr || stage == stage_dir.filename().string() || readable->count(stage) > 0,
             "stage " << stage_dir.filename().string() << " reads the outputs of stage '" << stage
                      << "' without declaring it among its dependencies");
  return workdir / stage;
}

Manifest StageContext::UpstreamManifest(const std::string& stage) const {
  std::string expected;
  if (fingerprints)
    if (const auto it = fingerprints->find(stage); it != fingerprints->end()) expected = it->second;
  return ReadMergedManifest(StageDir(stage), expected);
}

std::vector<StageItem> Stage::ListItems(const StageContext& context) {
  const std::vector<std::string> deps = dependencies();
  NGDF_CHECK(!deps.empty(), "stage " << name() << " has no dependency and must list its own items");
  const Manifest upstream = context.UpstreamManifest(deps.front());
  std::vector<Manifest> others;  // read once, not once per item
  for (size_t d = 1; d < deps.size(); ++d) others.push_back(context.UpstreamManifest(deps[d]));
  std::vector<StageItem> items;
  for (const auto& [id, record] : upstream.items) {
    if (record.status != ItemStatus::kDone) continue;
    Hasher hasher;
    hasher.Add(upstream.fingerprint).Add(record.input_hash);
    // Later dependencies must also have the item done; their state joins the hash.
    bool everywhere = true;
    for (const Manifest& other : others) {
      const auto it = other.items.find(id);
      everywhere = everywhere && it != other.items.end() && it->second.status == ItemStatus::kDone;
      if (everywhere) hasher.Add(other.fingerprint).Add(it->second.input_hash);
    }
    if (everywhere) items.push_back(StageItem{id, hasher.Digest()});
  }
  return items;
}

void StageRegistry::Register(StageFactory factory) {
  const std::string name = factory()->name();
  NGDF_CHECK(!Has(name), "stage " << name << " registered twice");
  factories_.emplace_back(name, factory);
}

std::vector<std::string> StageRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, factory] : factories_) names.push_back(name);
  return names;
}

bool StageRegistry::Has(const std::string& name) const { return Order(name) >= 0; }

int StageRegistry::Order(const std::string& name) const {
  for (size_t i = 0; i < factories_.size(); ++i)
    if (factories_[i].first == name) return static_cast<int>(i);
  return -1;
}

std::unique_ptr<Stage> StageRegistry::Create(const std::string& name) const {
  const int order = Order(name);
  if (order < 0) throw InputError("unknown stage '" + name + "'; did you mean '" + NearestWord(name, Names()) + "'?");
  return factories_[static_cast<size_t>(order)].second();
}

}  // namespace ngdf
