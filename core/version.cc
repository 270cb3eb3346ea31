#include "core/version.h"

#ifndef NGDF_VERSION_STRING
#define NGDF_VERSION_STRING "unknown"
#endif

namespace ngdf {
const char* VersionString() { return NGDF_VERSION_STRING; }
}  // namespace ngdf
