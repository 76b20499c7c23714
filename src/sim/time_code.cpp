// Time-code stripe encoder and decoder; the Python decoder is src/surgsync/sim/ground_truth.py.
#include "surgsync/sim/time_code.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace surgsync {
namespace sim {
namespace {

constexpr std::array<int, kTimeCodeSyncCells> kSyncPattern{1, 0, 1, 1, 0, 0, 1, 0};

int cellStartPx(int cell, int width_px) {
  return static_cast<int>((static_cast<int64_t>(cell) * width_px) / kTimeCodeCells);
}

std::array<int, kTimeCodeCells> timeCodeBits(int64_t t_c_ns) {
  const uint64_t value = static_cast<uint64_t>(t_c_ns);
  std::array<uint8_t, 8> bytes{};
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<uint8_t>(value >> (56 - 8 * i));
  const uint16_t crc = crc16Ccitt(bytes.data(), bytes.size());
  std::array<int, kTimeCodeCells> bits{};
  for (int i = 0; i < kTimeCodeSyncCells; ++i) bits[i] = kSyncPattern[i];
  for (int i = 0; i < kTimeCodeDataCells; ++i) {
    bits[kTimeCodeSyncCells + i] = static_cast<int>((value >> (63 - i)) & 1U);
  }
  for (int i = 0; i < kTimeCodeCrcCells; ++i) {
    bits[kTimeCodeSyncCells + kTimeCodeDataCells + i] = (crc >> (15 - i)) & 1U;
  }
  return bits;
}

}  // namespace

uint16_t crc16Ccitt(const uint8_t* bytes, size_t length) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < length; ++i) {
    crc ^= static_cast<uint16_t>(bytes[i]) << 8;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021)
                           : static_cast<uint16_t>(crc << 1);
    }
  }
  return crc;
}

int timeCodeStripeHeightPx(int image_height_px) {
  const int height = static_cast<int>(std::lround(image_height_px / double(kStripeHeightDivisor)));
  return std::min(image_height_px, std::max(kMinStripeHeightPx, height));
}

void drawTimeCode(int64_t t_c_ns, cv::Mat& image_bgr) {
  const std::array<int, kTimeCodeCells> bits = timeCodeBits(t_c_ns);
  const int height = timeCodeStripeHeightPx(image_bgr.rows);
  for (int i = 0; i < kTimeCodeCells; ++i) {
    const int x0 = cellStartPx(i, image_bgr.cols);
    const int x1 = cellStartPx(i + 1, image_bgr.cols);
    const cv::Scalar level = bits[i] ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0);
    image_bgr(cv::Rect(x0, 0, x1 - x0, height)).setTo(level);
  }
}

TimeCodeResult decodeTimeCode(const cv::Mat& image_bgr) {
  TimeCodeResult result;
  if (image_bgr.empty() || image_bgr.type() != CV_8UC3) {
    result.error = "time code: expected a non-empty 8-bit 3-channel image";
    return result;
  }
  if (image_bgr.cols < 2 * kTimeCodeCells) {
    result.error = "time code: image narrower than " + std::to_string(2 * kTimeCodeCells) + " px";
    return result;
  }
  const int height = timeCodeStripeHeightPx(image_bgr.rows);
  const int y0 = height / 4;
  const int y1 = std::max(y0 + 1, (3 * height) / 4);
  std::array<double, kTimeCodeCells> level{};
  for (int i = 0; i < kTimeCodeCells; ++i) {
    const int x0 = cellStartPx(i, image_bgr.cols);
    const int x1 = cellStartPx(i + 1, image_bgr.cols);
    const int width = x1 - x0;
    const int inner0 = x0 + width / 4;
    const int inner1 = std::max(inner0 + 1, x0 + (3 * width) / 4);
    const cv::Scalar mean = cv::mean(image_bgr(cv::Rect(inner0, y0, inner1 - inner0, y1 - y0)));
    level[i] = (mean[0] + mean[1] + mean[2]) / 3.0;
  }
  double white_sum = 0, black_sum = 0;
  int white_count = 0, black_count = 0;
  for (int i = 0; i < kTimeCodeSyncCells; ++i) {
    if (kSyncPattern[i]) {
      white_sum += level[i];
      ++white_count;
    } else {
      black_sum += level[i];
      ++black_count;
    }
  }
  const double white = white_sum / white_count;
  const double black = black_sum / black_count;
  if (white - black < 64.0) {
    result.error = "time code: no stripe (sync contrast too low)";
    return result;
  }
  const double threshold = 0.5 * (white + black);
  std::array<int, kTimeCodeCells> bits{};
  for (int i = 0; i < kTimeCodeCells; ++i) bits[i] = level[i] > threshold ? 1 : 0;
  for (int i = 0; i < kTimeCodeSyncCells; ++i) {
    if (bits[i] != kSyncPattern[i]) {
      result.error = "time code: sync pattern not found";
      return result;
    }
  }
  uint64_t value = 0;
  for (int i = 0; i < kTimeCodeDataCells; ++i) {
    value = (value << 1) | static_cast<uint64_t>(bits[kTimeCodeSyncCells + i]);
  }
  const int64_t t_c_ns = static_cast<int64_t>(value);
  if (timeCodeBits(t_c_ns) != bits) {
    result.error = "time code: check code mismatch (damaged stripe)";
    return result;
  }
  result.ok = true;
  result.t_c_ns = t_c_ns;
  return result;
}

}  // namespace sim
}  // namespace surgsync
