// PNG encoding of BGR frames for the clip (8-bit RGB PNG, as cv::imwrite writes a BGR Mat).
// PNG writing dominates the writer cost. Measured on this machine, one core, a 1080p BGR frame:
// cv::imencode level 1: 106-120 ms (any strategy); this encoder (libdeflate, "Up" row filter)
// level 1: 33 ms at the same size (~2.2 MB), level 0 (stored): 4 ms but 6.2 MB.
// bench/png_encode_bench (bench/png_encode_bench.cpp) reproduces the figures.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

struct libdeflate_compressor;

namespace surgsync {
namespace online {

enum class PngBackend { kLibdeflate, kOpenCv };

// Parses "libdeflate" / "opencv"; false for anything else.
bool parsePngBackend(const std::string& name, PngBackend* out);

// Not thread-safe: one encoder per writer thread.
class PngEncoder {
 public:
  // level: 0 (stored, fastest, largest) .. 9 (smallest).
  PngEncoder(PngBackend backend, int level);
  ~PngEncoder();
  PngEncoder(const PngEncoder&) = delete;
  PngEncoder& operator=(const PngEncoder&) = delete;

  // Encodes a CV_8UC3 BGR image into `out`. Returns false with a reason.
  bool encode(const cv::Mat& bgr, std::vector<uint8_t>* out, std::string* error);

 private:
  bool encodeLibdeflate(const cv::Mat& bgr, std::vector<uint8_t>* out, std::string* error);

  PngBackend backend_;
  int level_;
  ::libdeflate_compressor* compressor_ = nullptr;
  std::vector<uint8_t> filtered_;  // reused scanline buffer
  std::vector<uint8_t> deflated_;
};

}  // namespace online
}  // namespace surgsync
