// Shared helpers of the benchmarks: timing, the shared-data object loader, machine info.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>

#include "io/object_file.h"

namespace ngdf::bench {

inline double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Seconds per call of f: one warm-up call, then calls until half a second has passed.
template <typename F>
double SecondsPerCall(F&& f) {
  f();
  const auto start = std::chrono::steady_clock::now();
  int n = 0;
  double elapsed = 0;
  do {
    f();
    ++n;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  } while (elapsed < 0.5);
  return elapsed / n;
}

// An ACRONYM object as ingest would write it (scaled, centred), from <root>/grasps/<stem>.h5.
ObjectRecord LoadAcronymObject(const std::filesystem::path& root, const std::string& stem);

// $NGDF_SHARED_DATA/acronym or <source>/../shared/data/acronym.
std::filesystem::path DefaultAcronymRoot();

std::string MachineLine();

}  // namespace ngdf::bench
