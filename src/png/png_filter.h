// PNG row filters (RFC 2083 / PNG spec section 9) for 8-bit RGB, 3 bytes per pixel, plus the
// BGR -> RGB swap. Internal to surgsync_png.
#pragma once

#include <cstddef>
#include <cstdint>

namespace surgsync {
namespace png {
namespace detail {

enum FilterType : uint8_t {
  kFilterNone = 0,
  kFilterSub = 1,
  kFilterUp = 2,
  kFilterAverage = 3,
  kFilterPaeth = 4,
};

// Every RGB scanline buffer has this many zero bytes before byte 0 (the "pixel to the left" of
// the first pixel is zero) and at least this many bytes of slack after its last byte.
constexpr size_t kRowPad = 32;

// The candidates of the per-row search, in the order kernels write them.
constexpr int kCandidateCount = 4;
constexpr FilterType kCandidates[kCandidateCount] = {kFilterSub, kFilterUp, kFilterAverage,
                                                     kFilterPaeth};

struct FilterKernels {
  // rgb[i] = bgr with the first and third byte of each pixel swapped; n = 3 * width.
  void (*bgr_to_rgb)(const uint8_t* bgr, uint8_t* rgb, size_t n);
  // out[i] = cur[i] - up[i].
  void (*filter_up)(const uint8_t* cur, const uint8_t* up, uint8_t* out, size_t n);
  // out[k] = row filtered with kCandidates[k]; cost[k] = sum of |(int8_t)out[k][i]|.
  void (*filter_candidates)(const uint8_t* cur, const uint8_t* up, size_t n,
                            uint8_t* const out[kCandidateCount], uint64_t cost[kCandidateCount]);
};

const FilterKernels& scalarFilterKernels();
// nullptr when this build or this CPU has no AVX2.
const FilterKernels* avx2FilterKernels();

inline uint8_t paethPredictor(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = p > a ? p - a : a - p;
  const int pb = p > b ? p - b : b - p;
  const int pc = p > c ? p - c : c - p;
  if (pa <= pb && pa <= pc) return static_cast<uint8_t>(a);
  return static_cast<uint8_t>(pb <= pc ? b : c);
}

}  // namespace detail
}  // namespace png
}  // namespace surgsync
