// Compressed (JPEG) frames for camera_sim without the cost of encoding while publishing.
//
// A replay loop holds N frames of one camera, rendered and JPEG-encoded once at start: loop frame
// j shows the scene at, and its time code encodes, the capture time of schedule frame
// base_k + j (pixel time). Schedule frame k (k >= base_k) is then published with the bytes of loop
// frame (k - base_k) mod N and its own fresh stamp (capture time of k + latency + jitter). So the
// first pass is exactly as truthful as live rendering, and every later pass repeats pixels whose
// pixel time is (k - base_k) div N loop periods older than the true capture time. The publish log
// records both times and the loop index of every frame (docs/simulator.md, "Compressed cameras").
// The stereo pair shares base_k (one schedule), so left and right of one frame pair show the same
// pixel time.
#pragma once
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "surgsync/sim/scene_renderer.h"
#include "surgsync/sim/schedule.h"

namespace surgsync {
namespace sim {

// The "format" camera_sim's CompressedImage messages carry (compressed_image_transport's form).
constexpr const char* kJpegFormat = "bgr8; jpeg compressed bgr8";

// Baseline JPEG of a CV_8UC3 frame (libjpeg via cv::imencode). Throws std::runtime_error on
// failure (not expected for a valid frame).
void encodeJpeg(const cv::Mat& bgr, int quality, std::vector<uint8_t>* out);

struct ReplayFrame {
  int64_t pixel_time_ns = 0;  // the capture time the pixels show and the time code encodes
  std::vector<uint8_t> jpeg;
};

class JpegReplayLoop {
 public:
  // Renders frames base_k .. base_k + count - 1 of `schedule` (count >= 1) into `buffer` (reused,
  // CV_8UC3 of the renderer's camera size) and encodes each at `quality`.
  JpegReplayLoop(SceneRenderer& renderer, const FrameSchedule& schedule, int64_t base_k,
                 int count, int quality, cv::Mat& buffer);

  int64_t baseFrame() const { return base_k_; }
  int size() const { return static_cast<int>(frames_.size()); }
  // (k - base_k) mod N, in [0, N) also for k < base_k.
  int loopIndex(int64_t k) const;
  const ReplayFrame& frameFor(int64_t k) const { return frames_[loopIndex(k)]; }
  const ReplayFrame& frame(int j) const { return frames_[j]; }
  size_t totalBytes() const;

 private:
  int64_t base_k_;
  std::vector<ReplayFrame> frames_;
};

}  // namespace sim
}  // namespace surgsync
