// The JPEG replay loop of camera_sim: frame k is published with the bytes of loop frame
// (k - base) mod N, whose pixels (time code) show the capture time of schedule frame base + j.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "surgsync/sim/camera_model.h"
#include "surgsync/sim/jpeg_replay.h"
#include "surgsync/sim/scene_renderer.h"
#include "surgsync/sim/time_code.h"

namespace surgsync {
namespace sim {
namespace {

const std::string kConfigDir = std::string(SURGSYNC_SOURCE_DIR) + "/config";
constexpr int64_t kAnchorNs = 1'796'000'000'000'000'000LL;

SceneRenderer leftRenderer(int width, int height) {
  const CameraModel camera =
      loadCameraCalibration(kConfigDir + "/calibration/left.yaml").scaledTo(width, height);
  std::vector<SceneTool> tools;
  for (Arm arm : {Arm::PSM1, Arm::PSM2}) {
    const cv::Matx44d hand_eye = loadHandEye(handEyeOpenCvPath(kConfigDir + "/hand_eye", armSpec(arm).name));
    tools.push_back({ArmTrajectory(arm, kDefaultSeed), camera.cameraFromLeft() * hand_eye});
  }
  return SceneRenderer(camera, tools, kDefaultSeed);
}

// Loop of 4 at 60 Hz starting at schedule frame 10:
//   schedule k:  8  9 10 11 12 13 14 15 16 17 18
//   loop index:  2  3  0  1  2  3  0  1  2  3  0
TEST(JpegReplayLoop, LoopIndexWrapsAroundTheBaseFrame) {
  SceneRenderer renderer = leftRenderer(320, 240);
  const FrameSchedule schedule(kAnchorNs, 60.0, 20'000'000, 1'000'000, 3);
  cv::Mat buffer;
  const JpegReplayLoop loop(renderer, schedule, 10, 4, 90, buffer);
  ASSERT_EQ(loop.size(), 4);
  const int expected[] = {2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0};
  for (int64_t k = 8; k <= 18; ++k) EXPECT_EQ(loop.loopIndex(k), expected[k - 8]) << "k " << k;
}

TEST(JpegReplayLoop, EachFrameCarriesTheCaptureTimeOfItsFirstPass) {
  SceneRenderer renderer = leftRenderer(320, 240);
  const FrameSchedule schedule(kAnchorNs, 30.0, 0, 0, 5);
  cv::Mat buffer;
  const int64_t base_k = 7;
  const JpegReplayLoop loop(renderer, schedule, base_k, 5, 90, buffer);
  for (int j = 0; j < loop.size(); ++j) {
    const ReplayFrame& frame = loop.frame(j);
    EXPECT_EQ(frame.pixel_time_ns, schedule.captureTimeNs(base_k + j));
    ASSERT_GT(frame.jpeg.size(), 4u);
    EXPECT_EQ(frame.jpeg[0], 0xFF);
    EXPECT_EQ(frame.jpeg[1], 0xD8);
    const cv::Mat decoded = cv::imdecode(frame.jpeg, cv::IMREAD_COLOR);
    ASSERT_EQ(decoded.cols, 320);
    ASSERT_EQ(decoded.rows, 240);
    const TimeCodeResult code = decodeTimeCode(decoded);
    ASSERT_TRUE(code.ok) << code.error;
    EXPECT_EQ(code.t_c_ns, frame.pixel_time_ns) << "loop frame " << j;
  }
  // A later pass republishes the same bytes: the pixel time lags the true capture time by whole
  // loop passes.
  const int64_t k = base_k + 3 + 2 * 5;
  EXPECT_EQ(&loop.frameFor(k), &loop.frame(3));
  EXPECT_EQ(loop.frameFor(k).pixel_time_ns, schedule.captureTimeNs(base_k + 3));
  EXPECT_GT(schedule.captureTimeNs(k), loop.frameFor(k).pixel_time_ns);
}

TEST(JpegReplayLoop, RejectsAnEmptyLoop) {
  SceneRenderer renderer = leftRenderer(320, 240);
  const FrameSchedule schedule(kAnchorNs, 30.0, 0, 0, 5);
  cv::Mat buffer;
  EXPECT_THROW(JpegReplayLoop(renderer, schedule, 0, 0, 90, buffer), std::invalid_argument);
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
