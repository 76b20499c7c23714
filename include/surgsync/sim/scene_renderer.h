// Cheap renderer of one simulated camera: a tissue texture rendered once, each PSM drawn at the
// projection of its kinematics at the capture time (a grey shaft line, then a filled disc of the
// arm's marker colour centred exactly on the projected tool tip), the time-code stripe on top.
// Each frame restores only the regions it drew into the same buffer last time.
#pragma once
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "surgsync/sim/camera_model.h"
#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

constexpr double kTipMarkerRadiusM = 0.003;
constexpr int kMinTipMarkerRadiusPx = 4;
constexpr int kMaxTipMarkerRadiusPx = 80;
constexpr double kShaftDrawnLengthM = 0.06;

struct SceneTool {
  ArmTrajectory trajectory;
  cv::Matx44d camera_from_base;  // this camera <- the arm's base (hand-eye x stereo extrinsics)
};

// Marker colours (BGR), never produced by the tissue texture (whose red stays below 240).
cv::Scalar tipMarkerColourBgr(Arm arm);
cv::Scalar shaftColourBgr();
cv::Mat makeTissueTexture(int width_px, int height_px, uint64_t seed);

class SceneRenderer {
 public:
  SceneRenderer(const CameraModel& camera, std::vector<SceneTool> tools, uint64_t seed);
  // Renders the frame captured at t_c_ns into frame (CV_8UC3, camera size). Pass the same buffer
  // every time: only what changed is redrawn; a new buffer is filled completely.
  void render(int64_t t_c_ns, cv::Mat& frame);
  const CameraModel& camera() const { return camera_; }

 private:
  void markDirty(const cv::Rect& rect);

  CameraModel camera_;
  std::vector<SceneTool> tools_;
  cv::Mat background_;
  std::vector<cv::Rect> dirty_;
  const uchar* last_buffer_ = nullptr;
};

}  // namespace sim
}  // namespace surgsync
