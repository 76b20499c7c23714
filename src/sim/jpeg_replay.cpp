#include "surgsync/sim/jpeg_replay.h"

#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

namespace surgsync {
namespace sim {

void encodeJpeg(const cv::Mat& bgr, int quality, std::vector<uint8_t>* out) {
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, quality};
  if (!cv::imencode(".jpg", bgr, *out, params)) throw std::runtime_error("JPEG encoding failed");
}

JpegReplayLoop::JpegReplayLoop(SceneRenderer& renderer, const FrameSchedule& schedule,
                               int64_t base_k, int count, int quality, cv::Mat& buffer)
    : base_k_(base_k) {
  if (count < 1) throw std::invalid_argument("a replay loop needs at least one frame");
  const CameraModel& camera = renderer.camera();
  if (buffer.rows != camera.height_px || buffer.cols != camera.width_px || buffer.type() != CV_8UC3) {
    buffer.create(camera.height_px, camera.width_px, CV_8UC3);
  }
  frames_.resize(static_cast<size_t>(count));
  for (int j = 0; j < count; ++j) {
    ReplayFrame& frame = frames_[static_cast<size_t>(j)];
    frame.pixel_time_ns = schedule.captureTimeNs(base_k + j);
    renderer.render(frame.pixel_time_ns, buffer);
    encodeJpeg(buffer, quality, &frame.jpeg);
  }
}

int JpegReplayLoop::loopIndex(int64_t k) const {
  const int64_t n = static_cast<int64_t>(frames_.size());
  return static_cast<int>(((k - base_k_) % n + n) % n);
}

size_t JpegReplayLoop::totalBytes() const {
  size_t bytes = 0;
  for (const ReplayFrame& frame : frames_) bytes += frame.jpeg.size();
  return bytes;
}

}  // namespace sim
}  // namespace surgsync
