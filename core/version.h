#pragma once

namespace ngdf {
// "0.1.0 (git abc1234)" as configured by CMake.
const char* VersionString();
}  // namespace ngdf
