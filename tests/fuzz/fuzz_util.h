// Shared pieces of the fuzz targets (libFuzzer's LLVMFuzzerTestOneInput, also run over the seed
// corpus by replay_main.cc in the ordinary test build). The contract every target checks: bad
// input ends in an ngdf::Error (whose message names the file); anything else that escapes, a
// crash, a sanitizer report or a hang is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace ngdf::fuzz {

// A folder of this process's own under the system temporary folder.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    auto path = std::filesystem::temp_directory_path() / ("ngdf_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return dir;
}

inline std::filesystem::path WriteScratch(const std::string& name, const uint8_t* data, size_t size) {
  const auto path = ScratchDir() / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path;
}

// Runs f; an ngdf::Error is the expected answer to bad input, anything else aborts.
template <typename F>
void ExpectOnlyNgdfErrors(const char* what, F&& f) {
  static const bool verbose = std::getenv("NGDF_FUZZ_VERBOSE") != nullptr;
  try {
    f();
    if (verbose) std::fprintf(stderr, "  %s: read\n", what);
  } catch (const Error& e) {
    if (verbose) std::fprintf(stderr, "  %s: %s\n", what, e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: an exception that is not an ngdf::Error escaped: %s\n", what, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s: a non-std exception escaped\n", what);
    std::abort();
  }
}

// Reads the fuzz input front to back; past the end every read gives zeros.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  bool empty() const { return pos_ >= size_; }
  uint8_t Byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  template <typename T>
  T Raw() {
    T value{};
    const size_t n = std::min(sizeof(T), size_ - std::min(pos_, size_));
    std::memcpy(&value, data_ + std::min(pos_, size_), n);
    pos_ += sizeof(T);
    return value;
  }
  std::string Rest() {
    const size_t begin = std::min(pos_, size_);
    pos_ = size_;
    return std::string(reinterpret_cast<const char*>(data_) + begin, size_ - begin);
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

}  // namespace ngdf::fuzz
