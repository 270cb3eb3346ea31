#include "core/version.h"

#include "ngdf_git_version.h"  // generated at build time by cmake/GitVersion.cmake

namespace ngdf {
const char* VersionString() { return NGDF_VERSION_STRING; }
}  // namespace ngdf
