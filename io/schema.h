// Every ngdf file names its schema and version in two root attributes ("schema",
// "schema_version"; docs/formats.md). These open and create files that way.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "io/hdf5_file.h"

namespace ngdf {

// Throws InputError when `file` is not an HDF5 file of `schema` with version <= max_version.
void CheckSchema(const H5File& file, const std::string& schema, int max_version);
// `path` opened for reading and checked by CheckSchema.
H5File OpenSchemaFile(const std::filesystem::path& path, const std::string& schema, int max_version);
// `path` created (truncated) with its schema and version set.
H5File CreateSchemaFile(const std::filesystem::path& path, const std::string& schema, int64_t version);

}  // namespace ngdf
