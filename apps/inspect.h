// `ngdf inspect FILE`: a human summary of any file the project reads or writes.
#pragma once

#include <filesystem>
#include <ostream>

namespace ngdf {
void InspectFile(const std::filesystem::path& path, std::ostream& out);
}  // namespace ngdf
