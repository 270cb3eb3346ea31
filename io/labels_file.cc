#include "io/labels_file.h"

#include "core/error.h"
#include "io/hdf5_file.h"
#include "io/object_file.h"

namespace ngdf {

const char* PhaseName(int phase) {
  static const char* names[] = {"success", "collision", "closing", "linear", "rotational", "linear2"};
  return phase >= 0 && phase < 6 ? names[phase] : "unknown";
}

void WriteLabelsFile(const std::filesystem::path& path, const LabelsRecord& r,
                     const std::vector<std::pair<std::string, std::string>>& attributes) {
  H5File file = CreateSchemaFile(path, kLabelsSchema, kLabelsSchemaVersion);
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "object_file", r.object_file);
  file.SetAttribute("", "grasp_source", r.grasp_source);
  file.SetAttribute("", "phase_names", std::string("success,collision,closing,linear,rotational,linear2"));
  for (const auto& [key, value] : attributes) file.SetAttribute("", key, value);
  const uint64_t n = r.success.size();
  file.Write("labels/success", r.success, {n});
  file.Write("labels/phase", r.phase, {n});
  file.Write("labels/slip_m", r.slip_m, {n});
  file.Write("labels/opening_m", r.opening_m, {n});
  file.Write("labels/done", r.done, {n});
  if (!r.source_labels.empty()) file.Write("labels/source_labels", r.source_labels, {n});
  file.Close();
}

LabelsRecord ReadLabelsFile(const std::filesystem::path& path,
                            std::vector<std::pair<std::string, std::string>>* attributes) {
  H5File file = OpenSchemaFile(path, kLabelsSchema, kLabelsSchemaVersion);
  LabelsRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.object_file = file.HasAttribute("", "object_file") ? file.GetStringAttribute("", "object_file")
                                                       : "../ingest/" + r.object_id + ".h5";
  if (file.HasAttribute("", "grasp_source")) r.grasp_source = file.GetStringAttribute("", "grasp_source");
  r.success = file.Read<int8_t>("labels/success");
  r.phase = file.Read<int8_t>("labels/phase");
  r.slip_m = file.Read<float>("labels/slip_m");
  r.opening_m = file.Read<float>("labels/opening_m");
  r.done = file.Read<int8_t>("labels/done");
  if (file.Exists("labels/source_labels")) r.source_labels = file.Read<int8_t>("labels/source_labels");
  const size_t n = r.success.size();
  if (r.phase.size() != n || r.slip_m.size() != n || r.opening_m.size() != n || r.done.size() != n)
    throw InputError(path.string() + ": the labels/* datasets disagree on the number of grasps");
  if (attributes) {
    for (const auto& name : file.AttributeNames(""))
      if (name != "schema_version") attributes->emplace_back(name, file.GetStringAttribute("", name));
  }
  return r;
}

}  // namespace ngdf
