// Renderer + calibration files: the drawn tip is where the kinematics project, incremental
// redraws equal fresh renders, and the frame carries its capture time.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "surgsync/sim/camera_model.h"
#include "surgsync/sim/scene_renderer.h"
#include "surgsync/sim/time_code.h"

namespace surgsync {
namespace sim {
namespace {

const std::string kConfigDir = std::string(SURGSYNC_SOURCE_DIR) + "/config";
constexpr int64_t kEpochNs = 1'796'000'000'000'000'000LL;

struct Scene {
  CameraModel camera;
  std::vector<SceneTool> tools;
};

Scene loadScene(const std::string& camera_name, int width, int height) {
  Scene scene;
  scene.camera = loadCameraCalibration(kConfigDir + "/calibration/" + camera_name + ".yaml")
                     .scaledTo(width, height);
  for (Arm arm : {Arm::PSM1, Arm::PSM2, Arm::PSM3}) {
    const cv::Matx44d hand_eye = loadHandEye(handEyeOpenCvPath(kConfigDir + "/hand_eye", armSpec(arm).name));
    scene.tools.push_back({ArmTrajectory(arm, kDefaultSeed), scene.camera.cameraFromLeft() * hand_eye});
  }
  return scene;
}

// Centroid of the pixels with exactly this colour, and their count.
std::pair<cv::Point2d, int> colourCentroid(const cv::Mat& frame, const cv::Scalar& colour) {
  cv::Mat mask;
  cv::inRange(frame, colour, colour, mask);
  const cv::Moments m = cv::moments(mask, true);
  if (m.m00 == 0) return {{-1, -1}, 0};
  return {{m.m10 / m.m00, m.m01 / m.m00}, static_cast<int>(m.m00)};
}

TEST(SimRenderer, CalibrationFilesAreConsistent) {
  const CameraModel left = loadCameraCalibration(kConfigDir + "/calibration/left.yaml");
  const CameraModel right = loadCameraCalibration(kConfigDir + "/calibration/right.yaml");
  EXPECT_EQ(left.width_px, 1920);
  EXPECT_EQ(left.height_px, 1080);
  const double baseline_m = -right.projection(0, 3) / right.projection(0, 0);
  EXPECT_NEAR(baseline_m, -right.translation_from_left_m[0], 1e-12);
  EXPECT_GT(baseline_m, 0.0);
  EXPECT_THROW(loadCameraCalibration(kConfigDir + "/calibration/missing.yaml"), CalibrationError);
}

TEST(SimRenderer, TipMarkersAreDrawnAtTheProjectedKinematics) {
  int checked = 0;
  for (const std::string camera_name : {"left", "right", "side"}) {
    Scene scene = loadScene(camera_name, 1920, 1080);
    SceneRenderer renderer(scene.camera, scene.tools, 11);
    cv::Mat frame;
    for (int i = 0; i < 20; ++i) {
      const int64_t t_c_ns = kEpochNs + i * 517'000'000LL;
      renderer.render(t_c_ns, frame);
      const TimeCodeResult code = decodeTimeCode(frame);
      ASSERT_TRUE(code.ok) << code.error;
      EXPECT_EQ(code.t_c_ns, t_c_ns);
      std::vector<cv::Point2d> truths;
      for (const SceneTool& tool : scene.tools) {
        const cv::Vec3d tip = transformPoint(tool.camera_from_base, tool.trajectory.at(t_c_ns).pose.position_m);
        truths.push_back(*scene.camera.project(tip));
      }
      for (size_t a = 0; a < scene.tools.size(); ++a) {
        const cv::Point2d truth = truths[a];
        bool clear = truth.x > 100 && truth.x < 1820 && truth.y > 140 && truth.y < 980;
        for (size_t b = 0; b < truths.size(); ++b) {
          if (b != a && cv::norm(truths[b] - truth) < 2 * kMaxTipMarkerRadiusPx) clear = false;
        }
        if (!clear) continue;  // disc partly off-frame, under the stripe or covered by another
        const auto [centroid, pixels] =
            colourCentroid(frame, tipMarkerColourBgr(scene.tools[a].trajectory.arm()));
        ASSERT_GT(pixels, 40);
        EXPECT_NEAR(centroid.x, truth.x, 0.5) << camera_name << " frame " << i;
        EXPECT_NEAR(centroid.y, truth.y, 0.5) << camera_name << " frame " << i;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 60);  // most discs are checkable: the scene keeps the tools in view
}

TEST(SimRenderer, IncrementalRedrawEqualsAFreshRender) {
  Scene scene = loadScene("left", 960, 540);
  SceneRenderer reused(scene.camera, scene.tools, 4);
  SceneRenderer fresh(scene.camera, scene.tools, 4);
  std::array<cv::Mat, 2> rotation;  // two buffers in turn, as camera_sim's pool does
  for (int i = 0; i < 10; ++i) {
    const int64_t t_c_ns = kEpochNs + i * 250'000'000LL;
    cv::Mat& buffer = rotation[i % 2];
    reused.render(t_c_ns, buffer);
    cv::Mat new_buffer;
    fresh.render(t_c_ns, new_buffer);
    fresh.forget(new_buffer);
    EXPECT_EQ(cv::norm(buffer, new_buffer, cv::NORM_INF), 0.0) << "frame " << i;
  }
}

TEST(SimRenderer, HandEyeReaderAcceptsTheBareFragment) {
  const cv::Matx44d full = loadHandEye(handEyeOpenCvPath(kConfigDir + "/hand_eye", "PSM2"));
  const std::string path = ::testing::TempDir() + "/bare-registration.json";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "\"base-frame\": {\"reference-frame\": \"c\", \"transform\": [");
  for (int r = 0; r < 4; ++r) {
    std::fprintf(f, "%s[%.17g, %.17g, %.17g, %.17g]", r ? ", " : "", full(r, 0), full(r, 1),
                 full(r, 2), full(r, 3));
  }
  std::fprintf(f, "]}\n");
  std::fclose(f);
  EXPECT_EQ(cv::norm(loadHandEye(path) - full), 0.0);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace sim
}  // namespace surgsync

namespace surgsync {
namespace sim {
namespace {

// The tissue is one plane seen by every camera: the right view is the left one shifted by the
// disparity f * B / depth.
TEST(SimRenderer, StereoViewsOfTheTissueHaveThePlanesDisparity) {
  const CameraModel left = loadCameraCalibration(kConfigDir + "/calibration/left.yaml");
  const CameraModel right = loadCameraCalibration(kConfigDir + "/calibration/right.yaml");
  const TissuePlane plane;
  const cv::Mat left_view = renderTissuePlane(left, plane, 9);
  const cv::Mat right_view = renderTissuePlane(right, plane, 9);
  const double disparity_px =
      left.camera_matrix(0, 0) * -right.translation_from_left_m[0] / plane.depth_m;
  const cv::Rect patch(900, 500, 120, 80);
  cv::Mat score;
  cv::matchTemplate(right_view, left_view(patch), score, cv::TM_CCOEFF_NORMED);
  cv::Point best;
  double best_score = 0;
  cv::minMaxLoc(score, nullptr, &best_score, nullptr, &best);
  EXPECT_GT(best_score, 0.95);
  EXPECT_NEAR(patch.x - best.x, disparity_px, 1.0);
  EXPECT_EQ(best.y, patch.y);
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
