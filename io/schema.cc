#include "io/schema.h"

#include "core/error.h"

namespace ngdf {

void CheckSchema(const H5File& file, const std::string& schema, int max_version) {
  if (!file.HasAttribute("", "schema"))
    throw InputError(file.path().string() + ": has no 'schema' attribute; expected a " + schema + " file");
  const std::string found = file.GetStringAttribute("", "schema");
  if (found != schema) throw InputError(file.path().string() + ": is a " + found + " file, expected " + schema);
  const int64_t version = file.GetIntAttribute("", "schema_version");
  if (version > max_version)
    throw InputError(file.path().string() + ": " + schema + " version " + std::to_string(version) +
                     " is newer than this build reads (" + std::to_string(max_version) + ")");
}

H5File OpenSchemaFile(const std::filesystem::path& path, const std::string& schema, int max_version) {
  H5File file(path, H5File::Mode::kRead);
  CheckSchema(file, schema, max_version);
  return file;
}

H5File CreateSchemaFile(const std::filesystem::path& path, const std::string& schema, int64_t version) {
  H5File file(path, H5File::Mode::kCreate);
  file.SetAttribute("", "schema", schema);
  file.SetAttribute("", "schema_version", version);
  return file;
}

}  // namespace ngdf
