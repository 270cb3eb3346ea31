// `ngdf inspect FILE`: a human summary of any file the project reads or writes.
#pragma once

#include <filesystem>
#include <ostream>

namespace ngdf {

struct InspectOptions {
  std::filesystem::path png_dir;      // write PNG previews here ("" = none)
  int sample = 0;                     // which cloud of a clouds file to preview or export
  std::filesystem::path export_path;  // write that cloud to .pcd or .ply ("" = none)
};

void InspectFile(const std::filesystem::path& path, std::ostream& out, const InspectOptions& options = {});

}  // namespace ngdf
