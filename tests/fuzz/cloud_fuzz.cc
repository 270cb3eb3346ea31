// Fuzz target: the PCD and PLY readers (io/point_cloud_io.h), from bytes in memory. The first
// byte chooses the format (even: PCD, odd: PLY); the rest is the file.
#include "io/point_cloud_io.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  ngdf::fuzz::ByteReader in(data, size);
  const auto format = in.Byte() & 1 ? ngdf::CloudFileFormat::kPly : ngdf::CloudFileFormat::kPcd;
  const std::string bytes = in.Rest();
  ngdf::fuzz::ExpectOnlyNgdfErrors("cloud", [&] {
    const ngdf::LoadedCloud cloud = ngdf::ParsePointCloud(bytes, format, "fuzz.cloud");
    if (!cloud.points.allFinite()) {
      std::fprintf(stderr, "cloud: a non-finite point was returned\n");
      std::abort();
    }
  });
  return 0;
}
