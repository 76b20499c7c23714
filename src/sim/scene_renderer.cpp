#include "surgsync/sim/scene_renderer.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "surgsync/sim/time_code.h"

namespace surgsync {
namespace sim {
namespace {

constexpr int kSubpixelBits = 4;  // cv drawing shift: coordinates in 1/16 px
constexpr double kSubpixelScale = 1 << kSubpixelBits;

cv::Point toFixedPoint(const cv::Point2d& p) {
  const double limit = 1e6;  // keep far-off points representable; cv clips the line
  return cv::Point(static_cast<int>(std::lround(std::clamp(p.x, -limit, limit) * kSubpixelScale)),
                   static_cast<int>(std::lround(std::clamp(p.y, -limit, limit) * kSubpixelScale)));
}

}  // namespace

cv::Scalar tipMarkerColourBgr(Arm arm) {
  switch (arm) {
    case Arm::PSM1: return cv::Scalar(255, 255, 0);  // cyan
    case Arm::PSM2: return cv::Scalar(0, 255, 0);    // green
    case Arm::PSM3: return cv::Scalar(255, 0, 255);  // magenta
    case Arm::ECM: break;
  }
  return cv::Scalar(255, 0, 0);
}

cv::Scalar shaftColourBgr() { return cv::Scalar(50, 50, 50); }

cv::Mat makeTissueTexture(int width_px, int height_px, uint64_t seed) {
  cv::RNG rng(seed);
  // Coarse noise blown up gives soft blotches; a finer layer adds grain.
  cv::Mat coarse(std::max(2, height_px / 24), std::max(2, width_px / 24), CV_32FC1);
  rng.fill(coarse, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::Mat blotches;
  cv::resize(coarse, blotches, cv::Size(width_px, height_px), 0, 0, cv::INTER_CUBIC);
  cv::Mat grain(height_px, width_px, CV_32FC1);
  rng.fill(grain, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::Mat shade = 0.8 * blotches + 0.2 * grain;
  cv::Mat texture(height_px, width_px, CV_8UC3);
  for (int y = 0; y < height_px; ++y) {
    const float* s = shade.ptr<float>(y);
    cv::Vec3b* out = texture.ptr<cv::Vec3b>(y);
    for (int x = 0; x < width_px; ++x) {
      const float v = std::clamp(s[x], 0.0f, 1.0f);
      out[x] = cv::Vec3b(static_cast<uchar>(80 + 50 * v), static_cast<uchar>(70 + 50 * v),
                         static_cast<uchar>(160 + 70 * v));
    }
  }
  // A few darker vessels.
  for (int i = 0; i < 12; ++i) {
    std::vector<cv::Point> vessel;
    cv::Point p(rng.uniform(0, width_px), rng.uniform(0, height_px));
    for (int k = 0; k < 8; ++k) {
      vessel.push_back(p);
      p += cv::Point(rng.uniform(-width_px / 10, width_px / 10),
                     rng.uniform(-height_px / 10, height_px / 10));
    }
    cv::polylines(texture, vessel, false, cv::Scalar(70, 60, 140),
                  std::max(1, width_px / 640), cv::LINE_AA);
  }
  return texture;
}

cv::Mat renderTissuePlane(const CameraModel& camera, const TissuePlane& plane, uint64_t seed) {
  const int side_px = static_cast<int>(std::lround(2.0 * plane.half_extent_m / plane.metres_per_px));
  const cv::Mat texture = makeTissueTexture(side_px, side_px, seed);
  // texture pixel (u, v) <-> left-camera point A (u, v, 1): (s u - e, s v - e, depth)
  const double s = plane.metres_per_px, e = plane.half_extent_m;
  const cv::Matx33d a(s, 0, -e, 0, s, -e, 0, 0, plane.depth_m);
  // camera pixel ~ K (R X + T) = K (R A + T e3^T) (u, v, 1)
  cv::Matx33d m = camera.rotation_from_left * a;
  for (int r = 0; r < 3; ++r) m(r, 2) += camera.translation_from_left_m[r];
  const cv::Matx33d homography = camera.camera_matrix * m;
  cv::Mat view;
  cv::warpPerspective(texture, view, cv::Mat(homography), cv::Size(camera.width_px, camera.height_px),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(40, 30, 60));
  return view;
}

SceneRenderer::SceneRenderer(const CameraModel& camera, std::vector<SceneTool> tools,
                             uint64_t seed, const TissuePlane& plane)
    : camera_(camera),
      tools_(std::move(tools)),
      background_(renderTissuePlane(camera, plane, seed)) {}

void SceneRenderer::markDirty(std::vector<cv::Rect>& dirty, const cv::Rect& rect) const {
  const cv::Rect clipped = rect & cv::Rect(0, 0, camera_.width_px, camera_.height_px);
  if (clipped.area() > 0) dirty.push_back(clipped);
}

void SceneRenderer::render(int64_t t_c_ns, cv::Mat& frame) {
  frame.create(background_.size(), CV_8UC3);  // no-op for a buffer of the right size
  auto known = dirty_by_buffer_.find(frame.data);
  if (known == dirty_by_buffer_.end()) {
    if (dirty_by_buffer_.size() > 16) dirty_by_buffer_.clear();  // buffers come and go
    background_.copyTo(frame);
    known = dirty_by_buffer_.emplace(frame.data, std::vector<cv::Rect>()).first;
  } else {
    for (const cv::Rect& rect : known->second) background_(rect).copyTo(frame(rect));
  }
  std::vector<cv::Rect>& dirty = known->second;
  dirty.clear();

  struct Marker {
    cv::Point2d tip;
    int radius_px;
    Arm arm;
  };
  std::vector<Marker> markers;
  markers.reserve(tools_.size());
  const double focal_px = camera_.camera_matrix(0, 0);
  for (const SceneTool& tool : tools_) {
    const ArmState state = tool.trajectory.at(t_c_ns);
    const Vec3& tip_base = state.pose.position_m;
    const cv::Vec3d tip = transformPoint(tool.camera_from_base, tip_base);
    const std::optional<cv::Point2d> tip_px = camera_.project(tip);
    if (!tip_px) continue;
    // The shaft runs from the tip towards the remote centre of motion (the base origin).
    const double norm = std::sqrt(tip_base[0] * tip_base[0] + tip_base[1] * tip_base[1] +
                                  tip_base[2] * tip_base[2]);
    const double along = 1.0 - kShaftDrawnLengthM / norm;
    const Vec3 shaft_base{tip_base[0] * along, tip_base[1] * along, tip_base[2] * along};
    const std::optional<cv::Point2d> shaft_px =
        camera_.project(transformPoint(tool.camera_from_base, shaft_base));
    const int radius_px = std::clamp(static_cast<int>(std::lround(focal_px * kTipMarkerRadiusM /
                                                                  tip[2])),
                                     kMinTipMarkerRadiusPx, kMaxTipMarkerRadiusPx);
    if (shaft_px) {
      const int thickness = std::max(2, radius_px);
      cv::line(frame, toFixedPoint(*tip_px), toFixedPoint(*shaft_px), shaftColourBgr(), thickness,
               cv::LINE_8, kSubpixelBits);
      const cv::Point2d lo(std::min(tip_px->x, shaft_px->x), std::min(tip_px->y, shaft_px->y));
      const cv::Point2d hi(std::max(tip_px->x, shaft_px->x), std::max(tip_px->y, shaft_px->y));
      const double pad = thickness + 2.0;
      if (hi.x > -pad && hi.y > -pad && lo.x < camera_.width_px + pad &&
          lo.y < camera_.height_px + pad) {
        const cv::Point2d clo(std::max(lo.x, -pad), std::max(lo.y, -pad));
        const cv::Point2d chi(std::min(hi.x, camera_.width_px + pad),
                              std::min(hi.y, camera_.height_px + pad));
        markDirty(dirty, cv::Rect(cv::Point(static_cast<int>(clo.x - pad), static_cast<int>(clo.y - pad)),
                           cv::Point(static_cast<int>(chi.x + pad) + 1,
                                     static_cast<int>(chi.y + pad) + 1)));
      }
    }
    markers.push_back({*tip_px, radius_px, tool.trajectory.arm()});
  }
  // Discs after every shaft: a disc is only ever covered by another disc.
  for (const Marker& m : markers) {
    cv::circle(frame, toFixedPoint(m.tip), m.radius_px << kSubpixelBits,
               tipMarkerColourBgr(m.arm), cv::FILLED, cv::LINE_8, kSubpixelBits);
    const int reach = m.radius_px + 2;
    if (std::abs(m.tip.x) < 1e6 && std::abs(m.tip.y) < 1e6) {
      markDirty(dirty, cv::Rect(static_cast<int>(m.tip.x) - reach, static_cast<int>(m.tip.y) - reach,
                         2 * reach + 1, 2 * reach + 1));
    }
  }
  drawTimeCode(t_c_ns, frame);
}

}  // namespace sim
}  // namespace surgsync
