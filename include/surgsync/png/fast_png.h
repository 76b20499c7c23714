// Fast PNG encoder for 8-bit BGR frames (issue #12 item 3). PNG encoding is most of the clip
// writers' cost, and libdeflate level 1 with the Up filter (src/online/png_encoder.cpp) takes
// 31-55 ms per 1080p frame, cv::imencode 110-130 ms. This encoder picks a PNG filter per row with
// AVX2 (when the CPU has it; portable kernels otherwise), then codes each band of ~1 MiB of
// filtered rows as one dynamic-Huffman deflate block: literals, plus runs of zero bytes as
// distance-1 matches, no match search. Measured on one core of an AMD EPYC (Zen 2, family 23
// model 49, 2.25 GHz VM), one 1920x1080 frame of the camera simulator, median of 40 runs:
//   effort 2 (best of Sub/Up/Average/Paeth per row)  8.2 ms, ratio 3.35 (scalar kernels: 15.4 ms)
//   effort 1 (Up filter, code from every 4th row)    5.4 ms, ratio 2.86 (7.1 ms)
//   effort 0 (stored: no compression)                2.1 ms, ratio 1.00 (3.4 ms)
//   libdeflate level 1 + Up (the online recorder)   30.4 ms, ratio 3.79
// (ratio = raw BGR bytes / PNG bytes; from Python through png_codec.py add ~0.5-1 ms.)
// bench/png_encode_bench.cpp reproduces them given the frame as a PNG file (its 4th argument).
// The output is an 8-bit RGB PNG (colour type 2) that libpng, cv::imdecode and cv2.imdecode read
// back exactly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace surgsync {
namespace png {
namespace detail {
class BandCoder;
}

// effort: how hard the encoder works. A recorder that falls behind lowers it.
constexpr int kEffortStored = 0;  // no compression: PNG filter None, stored deflate blocks
constexpr int kEffortFast = 1;    // Up filter on every row, Huffman code from every 4th row
constexpr int kEffortBest = 2;    // per row the one of Sub/Up/Average/Paeth with the smallest
                                  // sum of |signed byte|, Huffman code from all rows
constexpr int kDefaultEffort = kEffortBest;

// The most bytes encodeBgr can produce for a width x height image (0 when the size is invalid):
// about 1.75 x the raw size, as a block coded from sampled rows may exceed a stored one.
size_t maxEncodedSize(int width, int height);

// Reuses its buffers from one frame to the next. Not thread-safe: one encoder per thread.
class FastPngEncoder {
 public:
  // allow_simd = false forces the portable scalar kernels (tests compare both; output is equal).
  explicit FastPngEncoder(bool allow_simd = true);
  ~FastPngEncoder();
  FastPngEncoder(FastPngEncoder&&) noexcept;
  FastPngEncoder& operator=(FastPngEncoder&&) noexcept;

  // Encodes width x height 8-bit BGR pixels, row y starting at bgr + y * stride_bytes, as an
  // 8-bit RGB PNG into *out (replaced). Returns false with a reason in *error (if not null) for
  // a bad argument: null pointers, a non-positive size, stride_bytes < 3 * width, an effort
  // outside [kEffortStored, kEffortBest], an image too large for one IDAT chunk (~400 Mpx).
  bool encodeBgr(const uint8_t* bgr, int width, int height, size_t stride_bytes, int effort,
                 std::vector<uint8_t>* out, std::string* error);

  // The same, into dst (at least maxEncodedSize(width, height) bytes); *size gets the PNG size.
  bool encodeBgrTo(const uint8_t* bgr, int width, int height, size_t stride_bytes, int effort,
                   uint8_t* dst, size_t* size, std::string* error);

  // encodeBgrTo for pixels already in RGB order (a JPEG decoded straight to RGB): no channel
  // swap, and at effort 1 the Up filter reads the image rows in place (no copy of each row).
  bool encodeRgbTo(const uint8_t* rgb, int width, int height, size_t stride_bytes, int effort,
                   uint8_t* dst, size_t* size, std::string* error);

  // True when this encoder runs the AVX2 kernels.
  bool usesSimd() const { return use_simd_; }

 private:
  bool encodeTo(const uint8_t* pixels, bool rgb_order, int width, int height, size_t stride_bytes,
                int effort, uint8_t* dst, size_t* size, std::string* error);

  bool use_simd_;
  std::vector<uint8_t> rows_;     // two RGB scanlines (current, previous) with zero padding
  std::vector<uint8_t> filtered_; // four candidate filtered scanlines (effort 2)
  std::vector<uint8_t> band_;     // one band of filtered rows as deflate input
  std::unique_ptr<detail::BandCoder> coder_;  // its tables (512 KiB) are kept too
  std::vector<uint8_t> scratch_;  // encoded output for encodeBgr
};

// One-shot convenience wrapper around a fresh FastPngEncoder.
bool encodeBgr(const uint8_t* bgr, int width, int height, size_t stride_bytes, int effort,
               std::vector<uint8_t>* out, std::string* error);

}  // namespace png
}  // namespace surgsync

// C interface for Python (ctypes): src/surgsync/clip/png_codec.py.
extern "C" {
// Encodes as FastPngEncoder::encodeBgr (one reused encoder per calling thread). On success
// returns 0 and sets *out (free it with surgsync_png_free) and *out_size; on failure returns -1
// and surgsync_png_last_error() says why.
int surgsync_png_encode_bgr(const uint8_t* bgr, int width, int height, size_t stride, int effort,
                            uint8_t** out, size_t* out_size);
void surgsync_png_free(uint8_t* data);
// The same into the caller's dst of dst_capacity bytes (at least surgsync_png_max_encoded_size;
// -1 if smaller); *out_size gets the PNG size.
int surgsync_png_encode_bgr_into(const uint8_t* bgr, int width, int height, size_t stride,
                                 int effort, uint8_t* dst, size_t dst_capacity, size_t* out_size);
// maxEncodedSize: 0 for a non-positive size.
size_t surgsync_png_max_encoded_size(int width, int height);
// The reason for this thread's last failure ("" when none).
const char* surgsync_png_last_error(void);
}
