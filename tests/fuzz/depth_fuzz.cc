// Fuzz target: the captured-depth readers (perception/depth_image.h) on a file: byte 0 chooses a
// .npy depth image, a 16-bit .png depth image or a camera .json; the rest is the file. A depth
// image read must have the size its header declares; a camera read must be one the
// back-projection can use; the back-projection of a read image returns only finite points.
#include "perception/depth_image.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* kFiles[] = {"depth.npy", "depth.png", "camera.json"};
  ngdf::fuzz::ByteReader in(data, size);
  const int kind = in.Byte() % 3;
  const std::string bytes = in.Rest();
  const auto path =
      ngdf::fuzz::WriteScratch(kFiles[kind], reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  ngdf::fuzz::ExpectOnlyNgdfErrors("depth", [&] {
    if (kind == 2) {
      const ngdf::CameraIntrinsics camera = ngdf::ReadCameraFile(path);
      if (!(camera.fx > 0) || !(camera.fy > 0) || camera.rows < 1 || camera.cols < 1) {
        std::fprintf(stderr, "depth: a camera with no usable focal length or size was returned\n");
        std::abort();
      }
      return;
    }
    const ngdf::CapturedDepth depth = ngdf::LoadDepthImage(path);
    if (depth.rows < 1 || depth.cols < 1 || depth.metres.size() != size_t(depth.rows) * size_t(depth.cols)) {
      std::fprintf(stderr, "depth: an image whose pixels do not match its size was returned\n");
      std::abort();
    }
    ngdf::CameraIntrinsics camera;
    camera.fx = camera.fy = 500;
    camera.cx = depth.cols / 2.0;
    camera.cy = depth.rows / 2.0;
    camera.rows = depth.rows;
    camera.cols = depth.cols;
    const ngdf::PointsF points = ngdf::BackProject(depth, camera);
    if (!points.allFinite()) {
      std::fprintf(stderr, "depth: the back-projection returned a point that is not finite\n");
      std::abort();
    }
  });
  return 0;
}
