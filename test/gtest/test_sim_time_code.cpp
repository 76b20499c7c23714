// Time-code stripe: exact round trip, through PNG, JPEG and resizing; damage is detected.
#include <gtest/gtest.h>

#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "surgsync/sim/scene_renderer.h"
#include "surgsync/sim/time_code.h"

namespace surgsync {
namespace sim {
namespace {

const int64_t kTimes[] = {0, 1, -1, 1'796'000'000'123'456'789LL,
                          std::numeric_limits<int64_t>::max(), std::numeric_limits<int64_t>::min()};

cv::Mat frameWithCode(int64_t t_ns, int width = 1920, int height = 1080) {
  cv::Mat frame = makeTissueTexture(width, height, 3);
  drawTimeCode(t_ns, frame);
  return frame;
}

cv::Mat throughCodec(const cv::Mat& frame, const std::string& ext, int quality) {
  std::vector<uchar> bytes;
  std::vector<int> params;
  if (ext == ".jpg") params = {cv::IMWRITE_JPEG_QUALITY, quality};
  EXPECT_TRUE(cv::imencode(ext, frame, bytes, params));
  return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

TEST(SimTimeCode, RoundTripIsExact) {
  for (int64_t t : kTimes) {
    const TimeCodeResult r = decodeTimeCode(frameWithCode(t));
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.t_c_ns, t);
  }
}

TEST(SimTimeCode, SurvivesPngAndJpegQuality80) {
  for (int64_t t : kTimes) {
    for (const auto& [ext, quality] : {std::pair<std::string, int>{".png", 0}, {".jpg", 80},
                                       {".jpg", 50}}) {
      const TimeCodeResult r = decodeTimeCode(throughCodec(frameWithCode(t), ext, quality));
      ASSERT_TRUE(r.ok) << ext << " q" << quality << ": " << r.error;
      EXPECT_EQ(r.t_c_ns, t);
    }
  }
}

TEST(SimTimeCode, SurvivesDownscalingAndSmallFrames) {
  const int64_t t = 1'796'000'000'987'654'321LL;
  for (const cv::Size size : {cv::Size(960, 540), cv::Size(640, 360), cv::Size(1280, 1024)}) {
    cv::Mat small;
    cv::resize(frameWithCode(t), small, size, 0, 0, cv::INTER_AREA);
    const TimeCodeResult r = decodeTimeCode(throughCodec(small, ".jpg", 80));
    ASSERT_TRUE(r.ok) << size << ": " << r.error;
    EXPECT_EQ(r.t_c_ns, t);
  }
  const TimeCodeResult r = decodeTimeCode(frameWithCode(t, 640, 480));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.t_c_ns, t);
}

TEST(SimTimeCode, DamagedStripeFailsTheCheckCode) {
  const int64_t t = 1'796'000'000'000'000'000LL;
  cv::Mat frame = frameWithCode(t);
  // Invert one data cell (cell 40 of 88).
  const int x0 = 40 * 1920 / kTimeCodeCells, x1 = 41 * 1920 / kTimeCodeCells;
  cv::Mat cell = frame(cv::Rect(x0, 0, x1 - x0, timeCodeStripeHeightPx(1080)));
  cv::bitwise_not(cell, cell);
  const TimeCodeResult r = decodeTimeCode(frame);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("check code"), std::string::npos) << r.error;
}

TEST(SimTimeCode, FrameWithoutStripeIsRejected) {
  const TimeCodeResult r = decodeTimeCode(makeTissueTexture(1920, 1080, 5));
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.error.empty());
  EXPECT_FALSE(decodeTimeCode(cv::Mat()).ok);
}

TEST(SimTimeCode, Crc16CcittMatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(crc16Ccitt(reinterpret_cast<const uint8_t*>(check.data()), check.size()), 0x29B1);
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
