// Cheap renderer of one simulated camera: the tissue, a textured plane facing the endoscope at
// the contact depth, is projected into each camera once (so left, right and side views agree, and
// the stereo pair has the disparity of that depth); then each PSM is drawn at the
// projection of its kinematics at the capture time (a grey shaft line, then a filled disc of the
// arm's marker colour centred exactly on the projected tool tip), the time-code stripe on top.
// Each frame restores only the regions last drawn into that same buffer (a few buffers may be
// used in rotation: each keeps its own list).
#pragma once
#include <cstdint>
#include <map>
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

// The tissue: the plane z = depth_m of the left endoscope camera, textured over
// [-half_extent_m, half_extent_m]^2 at metres_per_px (outside it the view is dark).
struct TissuePlane {
  double depth_m = 0.104;
  double half_extent_m = 0.25;
  double metres_per_px = 0.0002;
};
// The plane as this camera sees it (one homography warp of the seeded texture).
cv::Mat renderTissuePlane(const CameraModel& camera, const TissuePlane& plane, uint64_t seed);

class SceneRenderer {
 public:
  // seed: the tissue texture (the same for every camera of one world).
  SceneRenderer(const CameraModel& camera, std::vector<SceneTool> tools, uint64_t seed,
                const TissuePlane& plane = TissuePlane());
  // Renders the frame captured at t_c_ns into frame (CV_8UC3, camera size). Reuse buffers: only
  // what changed is redrawn; a buffer never seen before is filled completely. Buffers are known
  // by address: forget() one before freeing it, or a new buffer at that address is not redrawn.
  void render(int64_t t_c_ns, cv::Mat& frame);
  void forget(const cv::Mat& frame) { dirty_by_buffer_.erase(frame.data); }
  const CameraModel& camera() const { return camera_; }

 private:
  void markDirty(std::vector<cv::Rect>& dirty, const cv::Rect& rect) const;

  CameraModel camera_;
  std::vector<SceneTool> tools_;
  cv::Mat background_;
  std::map<const uchar*, std::vector<cv::Rect>> dirty_by_buffer_;
};

}  // namespace sim
}  // namespace surgsync
