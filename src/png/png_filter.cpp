// Portable (scalar) row filters; g++ -O3 vectorizes the simple ones with SSE2.
#include "png_filter.h"

namespace surgsync {
namespace png {
namespace detail {
namespace {

void bgrToRgbScalar(const uint8_t* bgr, uint8_t* rgb, size_t n) {
  for (size_t i = 0; i + 2 < n; i += 3) {
    rgb[i] = bgr[i + 2];
    rgb[i + 1] = bgr[i + 1];
    rgb[i + 2] = bgr[i];
  }
}

void filterUpScalar(const uint8_t* cur, const uint8_t* up, uint8_t* out, size_t n) {
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<uint8_t>(cur[i] - up[i]);
}

// One loop per filter, branch-free, so that g++ -O3 vectorizes them with plain SSE2.
uint64_t absCostSum(const uint8_t* v, size_t n) {
  uint64_t total = 0;
  for (size_t start = 0; start < n; start += size_t{1} << 24) {  // 2^24 x 128 fits 32 bits
    const size_t end = n - start < (size_t{1} << 24) ? n : start + (size_t{1} << 24);
    uint32_t sum = 0;
    for (size_t i = start; i < end; ++i) {
      const int s = static_cast<int8_t>(v[i]);
      sum += static_cast<uint32_t>(s < 0 ? -s : s);
    }
    total += sum;
  }
  return total;
}

void filterCandidatesScalar(const uint8_t* cur, const uint8_t* up, size_t n,
                            uint8_t* const out[kCandidateCount],
                            uint64_t cost[kCandidateCount]) {
  // cur[-3] and up[-3] are the zero padding for the first pixel.
  uint8_t* const sub = out[0];
  uint8_t* const upf = out[1];
  uint8_t* const avg = out[2];
  uint8_t* const paeth = out[3];
  for (size_t i = 0; i < n; ++i) sub[i] = static_cast<uint8_t>(cur[i] - cur[i - 3]);
  for (size_t i = 0; i < n; ++i) upf[i] = static_cast<uint8_t>(cur[i] - up[i]);
  for (size_t i = 0; i < n; ++i) {
    avg[i] = static_cast<uint8_t>(cur[i] - ((cur[i - 3] + up[i]) >> 1));
  }
  for (size_t i = 0; i < n; ++i) {
    const int16_t a = cur[i - 3], b = up[i], c = up[i - 3];
    const int16_t pa = static_cast<int16_t>(b > c ? b - c : c - b);
    const int16_t pb = static_cast<int16_t>(a > c ? a - c : c - a);
    const int16_t pcs = static_cast<int16_t>(a + b - 2 * c);
    const int16_t pc = static_cast<int16_t>(pcs < 0 ? -pcs : pcs);
    const int16_t pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
    paeth[i] = static_cast<uint8_t>(cur[i] - pred);
  }
  for (int k = 0; k < kCandidateCount; ++k) cost[k] = absCostSum(out[k], n);
}

}  // namespace

const FilterKernels& scalarFilterKernels() {
  static const FilterKernels kernels = {bgrToRgbScalar, filterUpScalar, filterCandidatesScalar};
  return kernels;
}

}  // namespace detail
}  // namespace png
}  // namespace surgsync
