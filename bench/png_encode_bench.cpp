// Times the clip's PNG encoders on a 1080p BGR frame (one thread) and prints the median ms per
// frame, size and compression ratio (raw BGR bytes / PNG bytes), per backend and level: the
// fast encoder (surgsync_png) at each effort, libdeflate and OpenCV at zlib levels.
// Usage: rosrun surgsync png_encode_bench [width height [repeats [frame.png]]]
// The frame is a smooth synthetic scene with sensor-like noise (a worst case for PNG would be pure
// noise, a best case a flat image; endoscope frames sit between), or the image file given (e.g.
// a simulator frame: the figures in include/surgsync/png/fast_png.h come from one).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "surgsync/online/png_encoder.h"
#include "surgsync/png/fast_png.h"
#include "surgsync/recorder/jpeg.h"

using surgsync::online::PngBackend;
using surgsync::online::PngEncoder;

namespace {

cv::Mat syntheticScene(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(x / 4 + y / 8),
                                            static_cast<uint8_t>(128 + (x * y) / 5000),
                                            static_cast<uint8_t>(200 - y / 6));
    }
  }
  cv::Mat noise(image.size(), CV_8UC3);
  cv::RNG(1).fill(noise, cv::RNG::NORMAL, 0, 6);
  image += noise;
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0);
  return image;
}

// Median ms of `repeats` runs of encode (after one warm-up run); false when it fails.
bool time(int repeats, const std::function<bool()>& encode, double* median_ms) {
  if (!encode()) return false;
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    encode();
    const auto elapsed = std::chrono::steady_clock::now() - start;
    ms.push_back(std::chrono::duration<double, std::milli>(elapsed).count());
  }
  std::sort(ms.begin(), ms.end());
  *median_ms = ms[ms.size() / 2];
  return true;
}

void print(const char* name, int level, double ms, size_t png_bytes, size_t raw_bytes) {
  std::printf("%-14s %d: %7.2f ms/frame  %5.2f MB  ratio %.2f\n", name, level, ms, png_bytes / 1e6,
              static_cast<double>(raw_bytes) / static_cast<double>(png_bytes));
}

}  // namespace

int main(int argc, char** argv) {
  const int width = argc > 2 ? std::atoi(argv[1]) : 1920;
  const int height = argc > 2 ? std::atoi(argv[2]) : 1080;
  const int repeats = std::max(1, argc > 3 ? std::atoi(argv[3]) : 5);
  cv::Mat image;
  if (argc > 4) {
    image = cv::imread(argv[4], cv::IMREAD_COLOR);
    if (image.empty()) {
      std::fprintf(stderr, "png_encode_bench: cannot read %s as a colour image\n", argv[4]);
      return 1;
    }
  } else {
    image = syntheticScene(width, height);
  }
  const size_t raw_bytes = image.total() * 3;
  std::printf("PNG encode, %dx%d BGR (%s), median of %d, one thread\n", image.cols, image.rows,
              argc > 4 ? argv[4] : "synthetic", repeats);
  std::vector<uint8_t> png;
  std::string error;
  double ms = 0;
  surgsync::png::FastPngEncoder fast;
  for (int effort = surgsync::png::kEffortBest; effort >= surgsync::png::kEffortStored; --effort) {
    const auto encode = [&] {
      return fast.encodeBgr(image.data, image.cols, image.rows, image.step[0], effort, &png,
                            &error);
    };
    const bool ok = time(repeats, encode, &ms);
    if (!ok) {
      std::printf("fast encode failed: %s\n", error.c_str());
      return 1;
    }
    print(fast.usesSimd() ? "fast (avx2)" : "fast (scalar)", effort, ms, png.size(), raw_bytes);
  }
  // The online writer's JPEG decode of a compressed camera's frame (q90 of this frame, as
  // camera_sim publishes): libjpeg-turbo straight to RGB into a reused buffer.
  {
    std::vector<uint8_t> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
    surgsync::recorder::ImageFrame frame;
    frame.jpeg_data = jpeg.data();
    frame.jpeg_size = jpeg.size();
    cv::Mat rgb;
    for (const auto& [name, method] : {std::make_pair("accurate", surgsync::recorder::JpegDecodeMethod::kAccurate),
                                       std::make_pair("fast", surgsync::recorder::JpegDecodeMethod::kFast)}) {
      if (!time(repeats, [&] { return surgsync::recorder::decodeToRgb(frame, &rgb, &error, method); }, &ms)) {
        std::printf("JPEG decode failed: %s\n", error.c_str());
        return 1;
      }
      std::printf("jpeg decode %-8s: %7.2f ms/frame  (the online writer's, q90 JPEG of %.2f MB)\n", name, ms,
                  jpeg.size() / 1e6);
    }
  }
  for (PngBackend backend : {PngBackend::kLibdeflate, PngBackend::kOpenCv}) {
    for (int level : {0, 1, 3, 6}) {
      PngEncoder encoder(backend, level);
      surgsync::recorder::ByteBuffer encoded;
      if (!time(repeats, [&] { return encoder.encode(image, &encoded, &error); }, &ms)) {
        std::printf("encode failed: %s\n", error.c_str());
        return 1;
      }
      print(backend == PngBackend::kLibdeflate ? "libdeflate" : "opencv", level, ms, encoded.size(),
            raw_bytes);
    }
  }
  return 0;
}
