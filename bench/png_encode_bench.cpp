// Times the clip's PNG encoders on a 1080p BGR frame (one thread) and prints ms per frame and
// size, per backend and level. Usage: rosrun surgsync png_encode_bench [width height repeats]
// The frame is a smooth synthetic scene with sensor-like noise (a worst case for PNG would be pure
// noise, a best case a flat image; endoscope frames sit between).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "surgsync/online/png_encoder.h"

using surgsync::online::PngBackend;
using surgsync::online::PngEncoder;

int main(int argc, char** argv) {
  const int width = argc > 2 ? std::atoi(argv[1]) : 1920;
  const int height = argc > 2 ? std::atoi(argv[2]) : 1080;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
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
  std::printf("PNG encode, %dx%d BGR, %d repeats, one thread\n", width, height, repeats);
  for (PngBackend backend : {PngBackend::kLibdeflate, PngBackend::kOpenCv}) {
    for (int level : {0, 1, 3, 6}) {
      PngEncoder encoder(backend, level);
      std::vector<uint8_t> png;
      std::string error;
      if (!encoder.encode(image, &png, &error)) {
        std::printf("encode failed: %s\n", error.c_str());
        return 1;
      }
      const auto start = std::chrono::steady_clock::now();
      for (int i = 0; i < repeats; ++i) encoder.encode(image, &png, &error);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count() / repeats;
      std::printf("%-10s level %d: %7.1f ms/frame  %5.2f MB\n",
                  backend == PngBackend::kLibdeflate ? "libdeflate" : "opencv", level, ms,
                  png.size() / 1e6);
    }
  }
  return 0;
}
