// 64-bit content hashes (XXH3) for fingerprints, printed as 16 hex digits.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace ngdf {

uint64_t HashBytes(std::string_view bytes, uint64_t seed = 0);
// Streams the file; throws InputError naming it when it cannot be read.
uint64_t HashFile(const std::filesystem::path& path);
std::string HexDigest(uint64_t hash);

// Incremental hashing of several pieces (each length-prefixed so "ab"+"c" != "a"+"bc").
class Hasher {
 public:
  Hasher();
  ~Hasher();
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;
  Hasher& Add(std::string_view piece);
  Hasher& Add(uint64_t value);
  uint64_t Digest() const;
  std::string HexDigest() const;

 private:
  void* state_;
};

}  // namespace ngdf
