// The time-code stripe: the true capture time t_c (int64 ns) written into the top rows of a frame.
//
// Layout (all positions relative to the image size, so a resized frame still decodes):
//   a stripe of height round(H / kStripeHeightDivisor) (at least kMinStripeHeightPx) across the
//   full width, cut into kTimeCodeCells equal cells: cell i spans x in
//   [floor(i * W / N), floor((i + 1) * W / N)). Cells are black (bit 0) or white (bit 1):
//   8 sync cells 1,0,1,1,0,0,1,0 | 64 bits of t_c as uint64, most significant first |
//   16 bits of CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over the 8 big-endian bytes of t_c.
// The decoder averages the central half of each cell, thresholds at the mean of the sync cells'
// black and white levels, and checks the sync pattern and the CRC. Blocks of ~22 px at 1080p
// survive PNG, JPEG quality 80 and downscaling to 640 px wide.
#pragma once
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace surgsync {
namespace sim {

constexpr int kTimeCodeSyncCells = 8;
constexpr int kTimeCodeDataCells = 64;
constexpr int kTimeCodeCrcCells = 16;
constexpr int kTimeCodeCells = kTimeCodeSyncCells + kTimeCodeDataCells + kTimeCodeCrcCells;
constexpr int kStripeHeightDivisor = 48;
constexpr int kMinStripeHeightPx = 8;

uint16_t crc16Ccitt(const uint8_t* bytes, size_t length);
int timeCodeStripeHeightPx(int image_height_px);
// Draws the stripe for t_c_ns into the top rows of a CV_8UC3 image.
void drawTimeCode(int64_t t_c_ns, cv::Mat& image_bgr);

struct TimeCodeResult {
  bool ok = false;
  int64_t t_c_ns = 0;
  std::string error;  // why decoding failed, one line
};
TimeCodeResult decodeTimeCode(const cv::Mat& image_bgr);

}  // namespace sim
}  // namespace surgsync
