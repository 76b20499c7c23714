// AVX2 row filters: 32 bytes per step, all four candidates and their costs in one pass. Built
// with __attribute__((target("avx2"))) so the library itself needs no -mavx2; they only run
// when the CPU reports AVX2 (avx2FilterKernels() checks), so older CPUs get the scalar ones.
#include "png_filter.h"

#if defined(__x86_64__)
#include <immintrin.h>

#define SURGSYNC_AVX2 __attribute__((target("avx2")))

namespace surgsync {
namespace png {
namespace detail {
namespace {

// 15 bytes (5 pixels) per step: the 16th byte written is rewritten by the next step.
SURGSYNC_AVX2 void bgrToRgbAvx2(const uint8_t* bgr, uint8_t* rgb, size_t n) {
  const __m128i swap = _mm_setr_epi8(2, 1, 0, 5, 4, 3, 8, 7, 6, 11, 10, 9, 14, 13, 12, 15);
  size_t i = 0;
  for (; i + 16 <= n; i += 15) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bgr + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(rgb + i), _mm_shuffle_epi8(v, swap));
  }
  for (; i + 2 < n; i += 3) {
    rgb[i] = bgr[i + 2];
    rgb[i + 1] = bgr[i + 1];
    rgb[i + 2] = bgr[i];
  }
}

SURGSYNC_AVX2 void filterUpAvx2(const uint8_t* cur, const uint8_t* up, uint8_t* out, size_t n) {
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cur + i));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(up + i));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), _mm256_sub_epi8(x, b));
  }
  for (; i < n; ++i) out[i] = static_cast<uint8_t>(cur[i] - up[i]);
}

// |v| as unsigned bytes for 8-bit unsigned lanes: max - min.
SURGSYNC_AVX2 inline __m256i absDiffU8(__m256i p, __m256i q) {
  return _mm256_sub_epi8(_mm256_max_epu8(p, q), _mm256_min_epu8(p, q));
}

// p <= q per unsigned byte, as 0xff / 0x00.
SURGSYNC_AVX2 inline __m256i lessEqualU8(__m256i p, __m256i q) {
  return _mm256_cmpeq_epi8(_mm256_min_epu8(p, q), p);
}

// Paeth predictor of 32 bytes (a left, b above, c upper-left) without widening: with
// pa = |b - c|, pb = |a - c|, the spec's pc = |(b - c) + (a - c)| is pa + pb when b - c and
// a - c have the same sign, else |pa - pb|. A saturated pa + pb (true value > 255) still
// compares as >= pa and >= pb, which is all the choice needs.
SURGSYNC_AVX2 inline __m256i paethAvx2(__m256i a, __m256i b, __m256i c) {
  const __m256i pa = absDiffU8(b, c);
  const __m256i pb = absDiffU8(a, c);
  const __m256i b_ge_c = lessEqualU8(c, b);
  const __m256i a_ge_c = lessEqualU8(c, a);
  const __m256i same_sign = _mm256_cmpeq_epi8(b_ge_c, a_ge_c);
  const __m256i pc = _mm256_blendv_epi8(absDiffU8(pa, pb), _mm256_adds_epu8(pa, pb), same_sign);
  const __m256i take_a = _mm256_and_si256(lessEqualU8(pa, pb), lessEqualU8(pa, pc));
  const __m256i b_or_c = _mm256_blendv_epi8(c, b, lessEqualU8(pb, pc));
  return _mm256_blendv_epi8(b_or_c, a, take_a);
}

// Adds sum |(int8_t)v| to the four 64-bit lanes of acc.
SURGSYNC_AVX2 inline __m256i addAbsCost(__m256i acc, __m256i v) {
  return _mm256_add_epi64(acc, _mm256_sad_epu8(_mm256_abs_epi8(v), _mm256_setzero_si256()));
}

SURGSYNC_AVX2 uint64_t horizontalSum(__m256i v) {
  const __m128i s = _mm_add_epi64(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return static_cast<uint64_t>(_mm_cvtsi128_si64(s)) +
         static_cast<uint64_t>(_mm_extract_epi64(s, 1));
}

SURGSYNC_AVX2 void filterCandidatesAvx2(const uint8_t* cur, const uint8_t* up, size_t n,
                                        uint8_t* const out[kCandidateCount],
                                        uint64_t cost[kCandidateCount]) {
  __m256i sub_acc = _mm256_setzero_si256(), up_acc = sub_acc, avg_acc = sub_acc,
          paeth_acc = sub_acc;
  const __m256i one = _mm256_set1_epi8(1);
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cur + i));
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cur + i - 3));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(up + i));
    const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(up + i - 3));
    const __m256i sub = _mm256_sub_epi8(x, a);
    const __m256i upf = _mm256_sub_epi8(x, b);
    // floor((a + b) / 2): avg_epu8 rounds up, so take back the odd bit.
    const __m256i mean = _mm256_sub_epi8(_mm256_avg_epu8(a, b),
                                         _mm256_and_si256(_mm256_xor_si256(a, b), one));
    const __m256i avg = _mm256_sub_epi8(x, mean);
    const __m256i paeth = _mm256_sub_epi8(x, paethAvx2(a, b, c));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out[0] + i), sub);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out[1] + i), upf);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out[2] + i), avg);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out[3] + i), paeth);
    sub_acc = addAbsCost(sub_acc, sub);
    up_acc = addAbsCost(up_acc, upf);
    avg_acc = addAbsCost(avg_acc, avg);
    paeth_acc = addAbsCost(paeth_acc, paeth);
  }
  cost[0] = horizontalSum(sub_acc);
  cost[1] = horizontalSum(up_acc);
  cost[2] = horizontalSum(avg_acc);
  cost[3] = horizontalSum(paeth_acc);
  if (i < n) {  // the last < 32 bytes
    uint8_t* const tail[kCandidateCount] = {out[0] + i, out[1] + i, out[2] + i, out[3] + i};
    uint64_t tail_cost[kCandidateCount];
    scalarFilterKernels().filter_candidates(cur + i, up + i, n - i, tail, tail_cost);
    for (int k = 0; k < kCandidateCount; ++k) cost[k] += tail_cost[k];
  }
}

}  // namespace

const FilterKernels* avx2FilterKernels() {
  static const FilterKernels kernels = {bgrToRgbAvx2, filterUpAvx2, filterCandidatesAvx2};
  static const bool supported = [] {
    __builtin_cpu_init();  // in case this runs before libgcc's own constructor
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return supported ? &kernels : nullptr;
}

}  // namespace detail
}  // namespace png
}  // namespace surgsync

#else  // not x86-64: scalar kernels only

namespace surgsync {
namespace png {
namespace detail {
const FilterKernels* avx2FilterKernels() { return nullptr; }
}  // namespace detail
}  // namespace png
}  // namespace surgsync

#endif
