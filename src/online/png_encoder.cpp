#include "surgsync/online/png_encoder.h"

#include <libdeflate.h>

#include "surgsync/png/fast_png.h"

#include <algorithm>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace surgsync {
namespace online {

namespace {

void appendBe32(std::vector<uint8_t>* out, uint32_t value) {
  out->push_back(static_cast<uint8_t>(value >> 24));
  out->push_back(static_cast<uint8_t>(value >> 16));
  out->push_back(static_cast<uint8_t>(value >> 8));
  out->push_back(static_cast<uint8_t>(value));
}

void appendChunk(std::vector<uint8_t>* out, const char type[4], const uint8_t* data, size_t size) {
  appendBe32(out, static_cast<uint32_t>(size));
  const size_t crc_from = out->size();
  out->insert(out->end(), type, type + 4);
  if (size > 0) out->insert(out->end(), data, data + size);
  appendBe32(out, static_cast<uint32_t>(libdeflate_crc32(0, out->data() + crc_from, size + 4)));
}

constexpr uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr uint8_t kFilterUp = 2;  // each byte minus the byte above: cheap and compresses well

}  // namespace

bool parsePngBackend(const std::string& name, PngBackend* out) {
  if (name == "fast") {
    *out = PngBackend::kFast;
  } else if (name == "libdeflate") {
    *out = PngBackend::kLibdeflate;
  } else if (name == "opencv") {
    *out = PngBackend::kOpenCv;
  } else {
    return false;
  }
  return true;
}

PngEncoder::PngEncoder(PngBackend backend, int level) : backend_(backend), level_(level) {
  if (backend_ == PngBackend::kLibdeflate) compressor_ = libdeflate_alloc_compressor(level_);
  if (backend_ == PngBackend::kFast) fast_ = std::make_unique<png::FastPngEncoder>();
}

PngEncoder::~PngEncoder() {
  if (compressor_) libdeflate_free_compressor(compressor_);
}

bool PngEncoder::encode(const cv::Mat& image, recorder::ByteBuffer* out, std::string* error,
                        bool rgb_order) {
  if (image.type() != CV_8UC3 || image.empty()) {
    *error = "PNG encoder needs a non-empty 8-bit 3-channel image";
    return false;
  }
  if (backend_ == PngBackend::kFast) {
    uint8_t* dst = out->reserve(png::maxEncodedSize(image.cols, image.rows));
    size_t size = 0;
    const bool ok =
        rgb_order ? fast_->encodeRgbTo(image.data, image.cols, image.rows, image.step[0], level_, dst, &size, error)
                  : fast_->encodeBgrTo(image.data, image.cols, image.rows, image.step[0], level_, dst, &size, error);
    if (!ok) return false;
    out->setSize(size);
    return true;
  }
  if (rgb_order) cv::cvtColor(image, bgr_, cv::COLOR_RGB2BGR);
  const cv::Mat& bgr = rgb_order ? bgr_ : image;
  if (backend_ == PngBackend::kLibdeflate) {
    if (!encodeLibdeflate(bgr, &encoded_, error)) return false;
  } else if (!cv::imencode(".png", bgr, encoded_, {cv::IMWRITE_PNG_COMPRESSION, level_})) {
    *error = "cv::imencode failed";
    return false;
  }
  std::copy(encoded_.begin(), encoded_.end(), out->reserve(encoded_.size()));
  out->setSize(encoded_.size());
  return true;
}

bool PngEncoder::encodeLibdeflate(const cv::Mat& bgr, std::vector<uint8_t>* out,
                                  std::string* error) {
  if (!compressor_) {
    *error = "libdeflate compressor could not be allocated for level " + std::to_string(level_);
    return false;
  }
  const int width = bgr.cols;
  const int height = bgr.rows;
  const size_t row_bytes = 3 * static_cast<size_t>(width);
  const size_t stride = 1 + row_bytes;  // filter-type byte + pixels
  filtered_.resize(stride * height);
  for (int y = 0; y < height; ++y) {
    const uint8_t* src = bgr.ptr<uint8_t>(y);
    const uint8_t* above = y > 0 ? bgr.ptr<uint8_t>(y - 1) : nullptr;
    uint8_t* dst = &filtered_[y * stride];
    dst[0] = kFilterUp;
    uint8_t* px = dst + 1;
    // PNG stores RGB: swap B and R while filtering.
    if (above) {
      for (size_t x = 0; x < row_bytes; x += 3) {
        px[x] = static_cast<uint8_t>(src[x + 2] - above[x + 2]);
        px[x + 1] = static_cast<uint8_t>(src[x + 1] - above[x + 1]);
        px[x + 2] = static_cast<uint8_t>(src[x] - above[x]);
      }
    } else {
      for (size_t x = 0; x < row_bytes; x += 3) {
        px[x] = src[x + 2];
        px[x + 1] = src[x + 1];
        px[x + 2] = src[x];
      }
    }
  }
  deflated_.resize(libdeflate_zlib_compress_bound(compressor_, filtered_.size()));
  const size_t deflated_size = libdeflate_zlib_compress(compressor_, filtered_.data(),
                                                        filtered_.size(), deflated_.data(),
                                                        deflated_.size());
  if (deflated_size == 0) {
    *error = "libdeflate compression failed";
    return false;
  }
  out->clear();
  out->reserve(deflated_size + 64);
  out->insert(out->end(), kPngSignature, kPngSignature + 8);
  const uint8_t ihdr[13] = {
      static_cast<uint8_t>(width >> 24),  static_cast<uint8_t>(width >> 16),
      static_cast<uint8_t>(width >> 8),   static_cast<uint8_t>(width),
      static_cast<uint8_t>(height >> 24), static_cast<uint8_t>(height >> 16),
      static_cast<uint8_t>(height >> 8),  static_cast<uint8_t>(height),
      8,  // bit depth
      2,  // colour type: truecolour (RGB)
      0, 0, 0};  // deflate, adaptive filtering, no interlace
  appendChunk(out, "IHDR", ihdr, sizeof(ihdr));
  appendChunk(out, "IDAT", deflated_.data(), deflated_size);
  appendChunk(out, "IEND", nullptr, 0);
  return true;
}

}  // namespace online
}  // namespace surgsync
