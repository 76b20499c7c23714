// PNG encoding of BGR frames for the clip (8-bit RGB PNG, as cv::imwrite writes a BGR Mat).
// PNG writing dominates the writer cost. Measured on one core (AMD EPYC 2.25 GHz), a 1080p
// simulator frame: the fast encoder (surgsync/png/fast_png.h, the default) 8.2 ms at ratio 3.35
// (effort 2), 5.4 ms at 2.86 (effort 1), 2.1 ms stored (effort 0); libdeflate level 1 with the
// "Up" filter 30 ms at 3.79; cv::imencode level 1 ~130 ms. bench/png_encode_bench reproduces them.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "surgsync/recorder/byte_buffer.h"

struct libdeflate_compressor;
namespace surgsync {
namespace png {
class FastPngEncoder;
}
}  // namespace surgsync

namespace surgsync {
namespace online {

enum class PngBackend { kFast, kLibdeflate, kOpenCv };

// Parses "fast" / "libdeflate" / "opencv"; false for anything else.
bool parsePngBackend(const std::string& name, PngBackend* out);

// Not thread-safe: one encoder per writer thread.
class PngEncoder {
 public:
  // level: the fast backend's effort 0 (stored) .. 2 (best); the others' zlib level 0 .. 9.
  PngEncoder(PngBackend backend, int level);
  ~PngEncoder();
  PngEncoder(const PngEncoder&) = delete;
  PngEncoder& operator=(const PngEncoder&) = delete;

  // Encodes a CV_8UC3 BGR image (rgb_order: RGB, e.g. a JPEG decoded with decodeToRgb) into `out`
  // (the fast backend straight into it, no copy: 1080p PNGs are MBs). Returns false with a reason.
  bool encode(const cv::Mat& image, recorder::ByteBuffer* out, std::string* error,
              bool rgb_order = false);
  // The fast backend's effort for the next frames (a writer that falls behind lowers it).
  void setLevel(int level) { level_ = level; }
  int level() const { return level_; }
  PngBackend backend() const { return backend_; }

 private:
  bool encodeLibdeflate(const cv::Mat& bgr, std::vector<uint8_t>* out, std::string* error);

  PngBackend backend_;
  int level_;
  ::libdeflate_compressor* compressor_ = nullptr;
  std::unique_ptr<png::FastPngEncoder> fast_;
  std::vector<uint8_t> filtered_;  // reused scanline buffer
  std::vector<uint8_t> deflated_;
  std::vector<uint8_t> encoded_;   // libdeflate / opencv output before it is copied to `out`
  cv::Mat bgr_;                    // libdeflate / opencv: an RGB image swapped back
};

}  // namespace online
}  // namespace surgsync
