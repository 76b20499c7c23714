// camera_sim: the simulated camera rig in one node. Two streams, each with its fixed capture
// schedule: the stereo endoscope (left + right, genlocked: one capture time per frame pair) and
// the side camera. Each camera renders and publishes on its own thread. Frame k is rendered for its capture time t_c and published at
// header.stamp = t_c + latency + jitter, not before that wall time (a capture card delivers late).
// A stream that falls more than a frame behind drops frames rather than publishing old ones.
// With ~image_transport compressed it publishes JPEG sensor_msgs/CompressedImage on
// <camera>/image_raw/compressed instead (an MJPEG grabber's stand-in): encoded per frame, or with
// ~compressed_replay_frames N > 0 replayed from N frames per camera encoded once at start (near
// zero CPU; ground truth in the publish log, see jpeg_replay.h).
// Parameters: config/sim.yaml. Node: nodes/camera_sim.cpp; nodelet (zero copy to recorders in the
// same manager): src/nodelets/camera_sim_nodelet.cpp.
#pragma once
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "surgsync/sim/jpeg_replay.h"
#include "surgsync/sim/publish_log.h"
#include "surgsync/sim/scene_renderer.h"
#include "surgsync/sim/schedule.h"
#include "surgsync/sim/wire_image.h"

namespace surgsync {
namespace sim {

// How frames are handed to roscpp.
enum class ImageMessages {
  // Rendered into a reused serialized buffer (WireImage): no copy on the way to a TCP socket.
  kWire,
  // A fresh sensor_msgs::ImagePtr per frame, never touched after publish(): subscribers in the
  // same process (nodelets) receive this pointer itself; remote ones get it serialized once.
  kShared,
};

class CameraSimNode {
 public:
  CameraSimNode(ros::NodeHandle nh, ros::NodeHandle private_nh,
                ImageMessages messages = ImageMessages::kWire);
  ~CameraSimNode();  // stop()
  bool configure();
  // Starts one publishing thread per camera and returns.
  void start();
  // Ends and joins the camera threads (also on ROS shutdown); idempotent.
  void stop();
  // start(), spin until shutdown, stop(): the node's main.
  void run();

 private:
  struct CameraView {
    std::string name;  // left, right, side
    std::unique_ptr<SceneRenderer> renderer;
    std::unique_ptr<WireImagePool> images;  // kWire: rendered into in place, published without a copy
    int width_px = 0;
    int height_px = 0;
    uint32_t seq = 0;
    sensor_msgs::CameraInfo info;
    ros::Publisher image_pub;
    ros::Publisher info_pub;
    uint32_t log_id = 0;
    std::atomic<int64_t> published{0};
    std::atomic<int64_t> dropped{0};
    std::atomic<int64_t> render_ns{0};   // time spent rendering (and JPEG encoding), for the rate log
    std::atomic<int64_t> publish_ns{0};  // time spent in publish()
    // Compressed modes: rendered here, then encoded (live) or replayed from `replay`.
    cv::Mat render_buffer;
    std::vector<uint8_t> jpeg;                     // live: the frame being published
    std::unique_ptr<JpegReplayLoop> replay;        // replay: the loop, made on the camera's thread
    std::vector<WireCompressedImage> replay_wire;  // replay, kWire: loop frame j serialized once
  };
  struct CameraStream {
    std::string name;  // stereo, side
    std::unique_ptr<FrameSchedule> schedule;
    double rate_hz = 0;
    int64_t replay_base_k = 0;  // replay: loop frame 0 stands for this schedule frame (both views)
    std::vector<std::unique_ptr<CameraView>> views;
  };

  bool addStream(const std::string& stream_name, const std::string& ns,
                 const std::vector<std::string>& view_names, const std::string& size_prefix,
                 std::vector<std::string>* log_topics);
  void cameraLoop(const CameraStream& stream, CameraView& view, int jitter_stream);
  // Renders frame k into a fresh message (kShared) or a free wire buffer (kWire) and publishes it.
  void renderAndPublish(const CameraStream& stream, CameraView& view, int64_t k, int jitter_stream);
  // Compressed modes: the JPEG of frame k (encoded now, or the replay loop's) with a fresh stamp.
  void publishCompressed(const CameraStream& stream, CameraView& view, int64_t k, int jitter_stream);
  // Replay mode: renders and encodes the view's loop (on its camera thread, before publishing).
  void prepareReplay(const CameraStream& stream, CameraView& view);
  bool readTransport();
  void logRates(const ros::WallTimerEvent& event);

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  ImageMessages messages_;
  bool compressed_ = false;  // ~image_transport compressed
  int jpeg_quality_ = 90;
  int replay_frames_ = 0;    // ~compressed_replay_frames; 0: encode every frame
  std::atomic<bool> running_{false};
  uint64_t seed_ = 0;
  OperatorProfile operator_profile_;  // ~operator_profile, ~operator_seed: tools drawn as dvrk_sim moves them
  std::string hand_eye_dir_;
  std::vector<Arm> drawn_arms_;
  TissuePlane tissue_;
  std::vector<std::unique_ptr<CameraStream>> streams_;
  std::vector<std::thread> threads_;
  std::unique_ptr<PublishLogWriter> publish_log_;
  ros::WallTimer rate_timer_;
  ros::WallTime last_rate_log_;
  std::vector<std::array<int64_t, 3>> last_totals_;  // per camera: published, render_ns, publish_ns
};

}  // namespace sim
}  // namespace surgsync
