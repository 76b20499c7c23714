#include "surgsync/png/fast_png.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>

#include "bit_writer.h"
#include "deflate_block.h"
#include "png_filter.h"

namespace surgsync {
namespace png {
namespace {

using detail::BitWriter;
using detail::FilterKernels;
using detail::kCandidateCount;
using detail::kRowPad;

constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
// Rows per deflate block. Each band gets its own Huffman code (adapts to the image's parts) and
// its own 512 KiB pair table (~30 us): at 1080p, 256 KiB bands cost 1.5 ms more per frame
// than 1 MiB ones for 0.3 % smaller files; a whole-image band saves 0.3 ms for 0.4 % larger.
constexpr size_t kBandTargetBytes = 1024 * 1024;
constexpr size_t kSlackBytes = 64;  // the bit writer stores 8 bytes at a time
constexpr size_t kChunkOverhead = 12;  // length, type, CRC
constexpr size_t kMaxChunkData = 0x7fffffff;  // PNG limit, one IDAT chunk here

size_t rowsPerBand(size_t row_bytes) { return std::max<size_t>(1, kBandTargetBytes / row_bytes); }

uint8_t* putBe32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v >> 24);
  p[1] = static_cast<uint8_t>(v >> 16);
  p[2] = static_cast<uint8_t>(v >> 8);
  p[3] = static_cast<uint8_t>(v);
  return p + 4;
}

// Writes a chunk whose data already sits at p + 8; returns the end of its CRC.
uint8_t* finishChunk(uint8_t* p, const char type[4], size_t data_size) {
  putBe32(p, static_cast<uint32_t>(data_size));
  std::memcpy(p + 4, type, 4);
  const uint32_t crc = libdeflate_crc32(0, p + 4, data_size + 4);
  return putBe32(p + 8 + data_size, crc);
}

// Effort 1 builds each band's code from every kSampleStep-th row only.
constexpr size_t kSampleStep = 4;

// Upper bound of the zlib stream. With exact counts the coder never writes a block bigger than
// stored ones (6 bytes per 65535 at most); with sampled counts a block is at most a header and
// kMaxLitLenBits per byte.
size_t maxZlibSize(int width, int height) {
  const size_t row_bytes = 1 + 3 * static_cast<size_t>(width);
  const size_t rows = static_cast<size_t>(height);
  const size_t bands = (rows + rowsPerBand(row_bytes) - 1) / rowsPerBand(row_bytes);
  const size_t raw = row_bytes * rows;
  const size_t stored = raw + 6 * (raw / 65535 + bands);
  const size_t dynamic = (raw * detail::kMaxLitLenBits + 7) / 8 + 640 * bands;
  return 2 + std::max(stored, dynamic) + 4;
}

bool fail(std::string* error, const std::string& reason) {
  if (error) *error = reason;
  return false;
}

bool checkArguments(const uint8_t* bgr, int width, int height, size_t stride_bytes, int effort,
                    std::string* error) {
  if (!bgr) return fail(error, "PNG encoder: image pointer is null");
  if (width <= 0 || height <= 0) {
    return fail(error, "PNG encoder: image size must be positive, got " + std::to_string(width) +
                           "x" + std::to_string(height));
  }
  const size_t n = 3 * static_cast<size_t>(width);  // pixel bytes per row
  if (stride_bytes < n) {
    return fail(error, "PNG encoder: stride " + std::to_string(stride_bytes) +
                           " bytes is less than 3 * width = " + std::to_string(n));
  }
  if (effort < kEffortStored || effort > kEffortBest) {
    return fail(error, "PNG encoder: effort must be " + std::to_string(kEffortStored) + ".." +
                           std::to_string(kEffortBest) + ", got " + std::to_string(effort));
  }
  if (maxZlibSize(width, height) > kMaxChunkData) {
    return fail(error, "PNG encoder: image too large for one IDAT chunk (" +
                           std::to_string(width) + "x" + std::to_string(height) + ")");
  }
  return true;
}

}  // namespace

size_t maxEncodedSize(int width, int height) {
  if (width <= 0 || height <= 0) return 0;
  const size_t ihdr = kChunkOverhead + 13, idat = kChunkOverhead + maxZlibSize(width, height);
  return sizeof(kSignature) + ihdr + idat + kChunkOverhead + kSlackBytes;
}

FastPngEncoder::FastPngEncoder(bool allow_simd)
    : use_simd_(allow_simd && detail::avx2FilterKernels() != nullptr),
      coder_(std::make_unique<detail::BandCoder>()) {}
FastPngEncoder::~FastPngEncoder() = default;
FastPngEncoder::FastPngEncoder(FastPngEncoder&&) noexcept = default;
FastPngEncoder& FastPngEncoder::operator=(FastPngEncoder&&) noexcept = default;

bool FastPngEncoder::encodeBgr(const uint8_t* bgr, int width, int height, size_t stride_bytes,
                               int effort, std::vector<uint8_t>* out, std::string* error) {
  if (!out) return fail(error, "PNG encoder: out is null");
  if (!checkArguments(bgr, width, height, stride_bytes, effort, error)) return false;
  const size_t bound = maxEncodedSize(width, height);
  if (scratch_.size() < bound) scratch_.resize(bound);
  size_t size = 0;
  if (!encodeBgrTo(bgr, width, height, stride_bytes, effort, scratch_.data(), &size, error)) {
    return false;
  }
  out->assign(scratch_.data(), scratch_.data() + size);
  return true;
}

bool FastPngEncoder::encodeBgrTo(const uint8_t* bgr, int width, int height, size_t stride_bytes,
                                 int effort, uint8_t* dst, size_t* size, std::string* error) {
  return encodeTo(bgr, false, width, height, stride_bytes, effort, dst, size, error);
}

bool FastPngEncoder::encodeRgbTo(const uint8_t* rgb, int width, int height, size_t stride_bytes,
                                 int effort, uint8_t* dst, size_t* size, std::string* error) {
  return encodeTo(rgb, true, width, height, stride_bytes, effort, dst, size, error);
}

bool FastPngEncoder::encodeTo(const uint8_t* pixels, bool rgb_order, int width, int height,
                              size_t stride_bytes, int effort, uint8_t* dst, size_t* size,
                              std::string* error) {
  if (!dst || !size) return fail(error, "PNG encoder: null destination or size");
  if (!checkArguments(pixels, width, height, stride_bytes, effort, error)) return false;
  const size_t n = 3 * static_cast<size_t>(width);  // pixel bytes per row
  const FilterKernels& kernels =
      use_simd_ ? *detail::avx2FilterKernels() : detail::scalarFilterKernels();
  const size_t row_bytes = 1 + n;
  const size_t band_rows = rowsPerBand(row_bytes);
  // Two RGB scanlines (current, previous), each with kRowPad zero bytes around it; zeroed per
  // image, so the previous row of row 0 is zero as the PNG spec says.
  const size_t line_stride = n + 2 * kRowPad;
  rows_.assign(2 * line_stride, 0);
  uint8_t* lines[2] = {rows_.data() + kRowPad, rows_.data() + line_stride + kRowPad};
  uint8_t* candidates[kCandidateCount] = {};
  if (effort == kEffortBest) {
    if (filtered_.size() < kCandidateCount * (n + kRowPad)) {
      filtered_.resize(kCandidateCount * (n + kRowPad));
    }
    for (int k = 0; k < kCandidateCount; ++k) candidates[k] = filtered_.data() + k * (n + kRowPad);
  }
  if (band_.size() < band_rows * row_bytes) band_.resize(band_rows * row_bytes);
  if (!coder_) coder_ = std::make_unique<detail::BandCoder>();  // moved from

  uint8_t* p = dst;
  std::memcpy(p, kSignature, sizeof(kSignature));
  p += sizeof(kSignature);
  uint8_t* ihdr = p + 8;
  putBe32(ihdr, static_cast<uint32_t>(width));
  putBe32(ihdr + 4, static_cast<uint32_t>(height));
  // 8 bits, truecolour (RGB), deflate, adaptive filtering, no interlace
  const uint8_t ihdr_tail[5] = {8, 2, 0, 0, 0};
  std::memcpy(ihdr + 8, ihdr_tail, sizeof(ihdr_tail));
  p = finishChunk(p, "IHDR", 13);

  uint8_t* idat = p;
  uint8_t* zlib = idat + 8;
  zlib[0] = 0x78;  // deflate, 32 KiB window
  zlib[1] = 0x01;  // fastest; (0x78 << 8 | 0x01) % 31 == 0
  BitWriter writer(zlib + 2);
  uint32_t adler = 1;
  const size_t image_rows = static_cast<size_t>(height);
  for (size_t band_start = 0; band_start < image_rows; band_start += band_rows) {
    const size_t rows = std::min(band_rows, image_rows - band_start);
    for (size_t r = 0; r < rows; ++r) {
      const size_t y = band_start + r;
      const uint8_t* src = pixels + y * stride_bytes;
      uint8_t* slot = band_.data() + r * row_bytes;
      if (effort == kEffortStored) {
        slot[0] = detail::kFilterNone;
        if (rgb_order) {
          std::memcpy(slot + 1, src, n);
        } else {
          kernels.bgr_to_rgb(src, slot + 1, n);
        }
        continue;
      }
      if (rgb_order && effort == kEffortFast) {  // the rows as they are; above row 0: zeros
        slot[0] = detail::kFilterUp;
        kernels.filter_up(src, y == 0 ? lines[1] : src - stride_bytes, slot + 1, n);
        continue;
      }
      uint8_t* cur = lines[y & 1];
      const uint8_t* up = lines[(y + 1) & 1];
      if (rgb_order) {
        std::memcpy(cur, src, n);  // effort 2's filters read the zero padding around the row
      } else {
        kernels.bgr_to_rgb(src, cur, n);
      }
      if (effort == kEffortFast) {
        slot[0] = detail::kFilterUp;
        kernels.filter_up(cur, up, slot + 1, n);
        continue;
      }
      uint64_t cost[kCandidateCount];
      kernels.filter_candidates(cur, up, n, candidates, cost);
      int best = 0;
      for (int k = 1; k < kCandidateCount; ++k) {
        if (cost[k] < cost[best]) best = k;
      }
      slot[0] = detail::kCandidates[best];
      std::memcpy(slot + 1, candidates[best], n);
    }
    const size_t band_size = rows * row_bytes;
    adler = libdeflate_adler32(adler, band_.data(), band_size);
    const bool final_block = band_start + rows == image_rows;
    if (effort == kEffortStored) {
      detail::writeStoredBlocks(&writer, final_block, band_.data(), band_size);
    } else {
      coder_->count(band_.data(), rows, row_bytes, effort == kEffortFast ? kSampleStep : 1);
      coder_->write(&writer, final_block, band_.data(), rows, row_bytes);
    }
  }
  writer.alignToByte();
  p = putBe32(writer.position(), adler);
  p = finishChunk(idat, "IDAT", static_cast<size_t>(p - zlib));
  p = finishChunk(p, "IEND", 0);
  *size = static_cast<size_t>(p - dst);
  return true;
}

bool encodeBgr(const uint8_t* bgr, int width, int height, size_t stride_bytes, int effort,
               std::vector<uint8_t>* out, std::string* error) {
  FastPngEncoder encoder;
  return encoder.encodeBgr(bgr, width, height, stride_bytes, effort, out, error);
}

}  // namespace png
}  // namespace surgsync

namespace {

thread_local std::string t_last_error;

// One encoder per calling thread, so that its buffers are reused from frame to frame.
surgsync::png::FastPngEncoder& threadEncoder() {
  thread_local surgsync::png::FastPngEncoder encoder;
  return encoder;
}

}  // namespace

extern "C" int surgsync_png_encode_bgr_into(const uint8_t* bgr, int width, int height,
                                            size_t stride, int effort, uint8_t* dst,
                                            size_t dst_capacity, size_t* out_size) {
  t_last_error.clear();
  if (!dst || !out_size) {
    t_last_error = "PNG encoder: dst or out_size is null";
    return -1;
  }
  *out_size = 0;
  const size_t bound = surgsync::png::maxEncodedSize(width, height);
  if (bound > 0 && dst_capacity < bound) {
    t_last_error = "PNG encoder: dst holds " + std::to_string(dst_capacity) + " bytes, needs " +
                   std::to_string(bound) + " (surgsync_png_max_encoded_size)";
    return -1;
  }
  try {
    return threadEncoder().encodeBgrTo(bgr, width, height, stride, effort, dst, out_size,
                                       &t_last_error)
               ? 0
               : -1;
  } catch (const std::exception& e) {
    t_last_error = std::string("PNG encoder: ") + e.what();
    return -1;
  }
}

extern "C" int surgsync_png_encode_bgr(const uint8_t* bgr, int width, int height, size_t stride,
                                       int effort, uint8_t** out, size_t* out_size) {
  t_last_error.clear();
  if (!out || !out_size) {
    t_last_error = "PNG encoder: out or out_size is null";
    return -1;
  }
  *out = nullptr;
  *out_size = 0;
  const size_t bound = surgsync::png::maxEncodedSize(width, height);
  uint8_t* buffer = static_cast<uint8_t*>(std::malloc(bound > 0 ? bound : 1));
  if (!buffer) {
    t_last_error = "PNG encoder: out of memory (" + std::to_string(bound) + " bytes)";
    return -1;
  }
  size_t size = 0;
  if (surgsync_png_encode_bgr_into(bgr, width, height, stride, effort, buffer, bound, &size) != 0) {
    std::free(buffer);
    return -1;
  }
  uint8_t* shrunk = static_cast<uint8_t*>(std::realloc(buffer, size));
  *out = shrunk ? shrunk : buffer;
  *out_size = size;
  return 0;
}

extern "C" void surgsync_png_free(uint8_t* data) { std::free(data); }

extern "C" size_t surgsync_png_max_encoded_size(int width, int height) {
  return surgsync::png::maxEncodedSize(width, height);
}

extern "C" const char* surgsync_png_last_error(void) { return t_last_error.c_str(); }
