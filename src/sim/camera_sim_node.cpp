#include "surgsync/sim/camera_sim_node.h"

#include <algorithm>

#include <boost/make_shared.hpp>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/image_encodings.h>

#include "surgsync/sim/camera_model.h"
#include "surgsync/sim/param_helpers.h"
#include "surgsync/ros_time.h"
#include "surgsync/sim/sim_clock.h"
#include "surgsync/sim/time_code.h"

namespace surgsync {
namespace sim {
namespace {

sensor_msgs::CameraInfo cameraInfoFromModel(const CameraModel& model, const std::string& frame_id) {
  sensor_msgs::CameraInfo info;
  info.header.frame_id = frame_id;
  info.width = static_cast<uint32_t>(model.width_px);
  info.height = static_cast<uint32_t>(model.height_px);
  info.distortion_model = "plumb_bob";
  info.D.assign(model.distortion.begin(), model.distortion.end());
  for (int i = 0; i < 9; ++i) {
    info.K[i] = model.camera_matrix.val[i];
    info.R[i] = model.rectification.val[i];
  }
  for (int i = 0; i < 12; ++i) info.P[i] = model.projection.val[i];
  return info;
}

// A fresh bgr8 message of the camera's size (pixels zeroed, to be rendered over).
sensor_msgs::ImagePtr newImageMessage(const std::string& frame_id, int width_px, int height_px) {
  auto image = boost::make_shared<sensor_msgs::Image>();
  image->header.frame_id = frame_id;
  image->width = static_cast<uint32_t>(width_px);
  image->height = static_cast<uint32_t>(height_px);
  image->encoding = sensor_msgs::image_encodings::BGR8;
  image->step = static_cast<uint32_t>(width_px * 3);
  image->data.resize(static_cast<size_t>(image->step) * height_px);
  return image;
}

}  // namespace

CameraSimNode::CameraSimNode(ros::NodeHandle nh, ros::NodeHandle private_nh,
                             ImageMessages messages)
    : nh_(nh), private_nh_(private_nh), messages_(messages) {}

CameraSimNode::~CameraSimNode() { stop(); }

bool CameraSimNode::readTransport() {
  const std::string transport = readParam<std::string>(private_nh_, "image_transport", "raw");
  if (transport != "raw" && transport != "compressed") {
    ROS_FATAL("camera_sim: ~image_transport '%s' is unknown: use raw (sensor_msgs/Image on "
              "image_raw) or compressed (JPEG sensor_msgs/CompressedImage on image_raw/compressed)",
              transport.c_str());
    return false;
  }
  compressed_ = transport == "compressed";
  jpeg_quality_ = readParam<int>(private_nh_, "jpeg_quality", jpeg_quality_);
  replay_frames_ = readParam<int>(private_nh_, "compressed_replay_frames", 60);
  if (jpeg_quality_ < 1 || jpeg_quality_ > 100 || replay_frames_ < 0 || replay_frames_ > 100000) {
    ROS_FATAL("camera_sim: ~jpeg_quality must be in 1..100 (got %d) and ~compressed_replay_frames "
              "in 0..100000 (got %d; 0: encode every frame)", jpeg_quality_, replay_frames_);
    return false;
  }
  private_nh_.setParam("image_transport", transport);
  if (compressed_) {
    private_nh_.setParam("compressed_replay_frames", replay_frames_);
    if (replay_frames_ > 0) {
      ROS_INFO("camera_sim: compressed, replaying %d JPEG frames per camera encoded at start (fresh "
               "stamps; true capture times in the publish log)", replay_frames_);
    } else {
      ROS_INFO("camera_sim: compressed, JPEG-encoding every frame (quality %d; costly at 1080p)",
               jpeg_quality_);
    }
  }
  return true;
}

bool CameraSimNode::configure() {
  if (!readTransport()) return false;
  seed_ = static_cast<uint64_t>(readParam<int>(private_nh_, "seed", static_cast<int>(kDefaultSeed)));
  if (!readOperatorProfile(private_nh_, "camera_sim", &operator_profile_)) return false;
  hand_eye_dir_ = resolveUrl(
      readParam<std::string>(private_nh_, "hand_eye_dir", "package://surgsync/config/hand_eye"));
  const std::optional<std::vector<Arm>> arms =
      parseArmList(readParam<std::string>(private_nh_, "arms", "PSM1 PSM2 ECM"), "arms");
  if (!arms) return false;
  tissue_.depth_m = readParam<double>(private_nh_, "tissue_depth_m", tissue_.depth_m);
  if (!(tissue_.depth_m > 0.0)) {
    ROS_FATAL("camera_sim: ~tissue_depth_m must be > 0");
    return false;
  }
  for (Arm arm : *arms) {
    if (armSpec(arm).is_psm) drawn_arms_.push_back(arm);
  }
  std::vector<std::string> log_topics;
  if (readParam<bool>(private_nh_, "enable_stereo", true) &&
      !addStream("stereo", readParam<std::string>(private_nh_, "stereo_namespace", "/endoscope"),
                 {"left", "right"}, "stereo_", &log_topics)) {
    return false;
  }
  if (readParam<bool>(private_nh_, "enable_side", true) &&
      !addStream("side", readParam<std::string>(private_nh_, "side_namespace", "/side"), {"side"},
                 "side_", &log_topics)) {
    return false;
  }
  if (streams_.empty()) {
    ROS_FATAL("camera_sim: both enable_stereo and enable_side are false: nothing to publish");
    return false;
  }
  const std::string log_path = readParam<std::string>(private_nh_, "publish_log", "");
  if (!log_path.empty()) {
    try {
      publish_log_ = std::make_unique<PublishLogWriter>(log_path, log_topics);
    } catch (const std::runtime_error& err) {
      ROS_FATAL("~publish_log: %s", err.what());
      return false;
    }
  }
  const double period_s = readParam<double>(private_nh_, "rate_log_period_s", 5.0);
  rate_timer_ = nh_.createWallTimer(ros::WallDuration(std::max(0.5, period_s)),
                                    &CameraSimNode::logRates, this);
  return true;
}

bool CameraSimNode::addStream(const std::string& stream_name, const std::string& ns,
                              const std::vector<std::string>& view_names,
                              const std::string& prefix, std::vector<std::string>* log_topics) {
  auto stream = std::make_unique<CameraStream>();
  stream->name = stream_name;
  stream->rate_hz = readParam<double>(private_nh_, prefix + "rate_hz",
                                      stream_name == "stereo" ? 60.0 : 30.0);
  const int width_px = readParam<int>(private_nh_, prefix + "width", 1920);
  const int height_px = readParam<int>(private_nh_, prefix + "height", 1080);
  const double latency_ms = readParam<double>(private_nh_, prefix + "latency_ms",
                                              stream_name == "stereo" ? 20.0 : 30.0);
  const double jitter_ms = readParam<double>(private_nh_, prefix + "jitter_ms", 1.0);
  if (!(stream->rate_hz > 0 && stream->rate_hz <= 240) || width_px < 2 * kTimeCodeCells ||
      height_px < kMinStripeHeightPx * 4 || latency_ms < 0 || jitter_ms < 0) {
    ROS_FATAL("camera_sim: ~%srate_hz must be in (0, 240], ~%swidth >= %d, ~%sheight >= %d, "
              "latency and jitter >= 0", prefix.c_str(), prefix.c_str(), 2 * kTimeCodeCells,
              prefix.c_str(), kMinStripeHeightPx * 4);
    return false;
  }
  const int64_t now_ns = nowNs();
  // Anchor captures on a whole second so that frame times are reproducible round numbers.
  const int64_t anchor_ns = (now_ns / 1'000'000'000 + 1) * 1'000'000'000;
  stream->schedule = std::make_unique<FrameSchedule>(
      anchor_ns, stream->rate_hz, msToNs(latency_ms), msToNs(jitter_ms),
      seed_ + streams_.size());
  // Replay: loop frame 0 is the frame captured now (a past time by the first publication).
  stream->replay_base_k = stream->schedule->firstFrameAtOrAfter(now_ns);

  for (const std::string& view_name : view_names) {
    auto view = std::make_unique<CameraView>();
    view->name = view_name;
    const std::string url = readParam<std::string>(
        private_nh_, view_name + "_camera_info_url",
        "package://surgsync/config/calibration/" + view_name + ".yaml");
    CameraModel model;
    std::vector<SceneTool> tools;
    try {
      const std::string path = resolveUrl(url);
      if (path.empty()) throw CalibrationError(url + ": package not found");
      model = loadCameraCalibration(path).scaledTo(width_px, height_px);
      for (Arm arm : drawn_arms_) {
        const cv::Matx44d left_from_base =
            loadHandEye(handEyeOpenCvPath(hand_eye_dir_, armSpec(arm).name));
        tools.push_back(
            {ArmTrajectory(arm, seed_, operator_profile_), model.cameraFromLeft() * left_from_base});
      }
    } catch (const CalibrationError& err) {
      ROS_FATAL("camera_sim: %s", err.what());
      return false;
    }
    view->renderer = std::make_unique<SceneRenderer>(model, std::move(tools), seed_, tissue_);
    const std::string base = view_names.size() > 1 ? ns + "/" + view_name : ns;
    view->info = cameraInfoFromModel(model, view_name + "_camera");
    view->width_px = width_px;
    view->height_px = height_px;
    // A few frames of send queue: a subscriber that stalls briefly still gets every frame.
    // Compressed: image_transport's topic name; the one advertised type (a WireCompressedImage
    // publishes as the same message).
    const std::string image_topic = base + (compressed_ ? "/image_raw/compressed" : "/image_raw");
    if (compressed_) {
      view->image_pub = nh_.advertise<sensor_msgs::CompressedImage>(image_topic, 5);
    } else if (messages_ == ImageMessages::kWire) {
      view->images = std::make_unique<WireImagePool>(view->info.header.frame_id, width_px, height_px);
      view->image_pub = nh_.advertise<WireImage>(image_topic, 5);
    } else {
      view->image_pub = nh_.advertise<sensor_msgs::Image>(image_topic, 5);
    }
    view->info_pub = nh_.advertise<sensor_msgs::CameraInfo>(base + "/camera_info", 5);
    view->log_id = static_cast<uint32_t>(log_topics->size());
    log_topics->push_back(image_topic);
    ROS_INFO("camera_sim: %s %dx%d at %.1f Hz, latency %.1f ms, jitter %.1f ms, "
             "calibration %s", image_topic.c_str(), width_px, height_px, stream->rate_hz,
             latency_ms, jitter_ms, url.c_str());
    stream->views.push_back(std::move(view));
  }
  streams_.push_back(std::move(stream));
  return true;
}

void CameraSimNode::prepareReplay(const CameraStream& stream, CameraView& view) {
  const int64_t start_ns = nowNs();
  view.replay = std::make_unique<JpegReplayLoop>(*view.renderer, *stream.schedule,
                                                 stream.replay_base_k, replay_frames_,
                                                 jpeg_quality_, view.render_buffer);
  if (messages_ == ImageMessages::kWire) {
    for (int j = 0; j < view.replay->size(); ++j) {
      view.replay_wire.push_back(
          makeWireCompressedImage(view.info.header.frame_id, kJpegFormat, view.replay->frame(j).jpeg));
    }
  }
  ROS_INFO("camera_sim: %s: %d JPEG frames (%.1f MB) rendered and encoded in %.2f s for replay",
           view.name.c_str(), view.replay->size(), view.replay->totalBytes() * 1e-6,
           (nowNs() - start_ns) * 1e-9);
}

void CameraSimNode::cameraLoop(const CameraStream& stream, CameraView& view, int jitter_stream) {
  if (compressed_ && replay_frames_ > 0) prepareReplay(stream, view);
  const FrameSchedule& schedule = *stream.schedule;
  const int64_t frame_period_ns = secToNs(1.0 / stream.rate_hz);
  int64_t k = schedule.firstFrameAtOrAfter(nowNs() + frame_period_ns);
  while (running_ && ros::ok()) {
    renderAndPublish(stream, view, k, jitter_stream);
    ++view.published;
    ++k;
    // More than a frame late: skip to the frame now due, as a capture device drops frames.
    const int64_t now_ns = nowNs();
    if (now_ns - schedule.stampNs(k, jitter_stream) > frame_period_ns) {
      const int64_t due = schedule.firstFrameAtOrAfter(now_ns - schedule.latencyNs());
      if (due > k) {
        view.dropped += due - k;
        k = due;
      }
    }
  }
}

void CameraSimNode::renderAndPublish(const CameraStream& stream, CameraView& view, int64_t k,
                                     int jitter_stream) {
  if (compressed_) {
    publishCompressed(stream, view, k, jitter_stream);
    return;
  }
  const FrameSchedule& schedule = *stream.schedule;
  const int64_t t_c_ns = schedule.captureTimeNs(k);
  const int64_t render_start_ns = nowNs();
  sensor_msgs::ImagePtr shared;
  WireImage* wire = nullptr;
  uint8_t* pixels = nullptr;
  if (messages_ == ImageMessages::kShared) {
    shared = newImageMessage(view.info.header.frame_id, view.width_px, view.height_px);
    pixels = shared->data.data();
  } else {
    wire = &view.images->acquire();
    pixels = wire->pixels();
  }
  cv::Mat frame(view.height_px, view.width_px, CV_8UC3, pixels);
  view.renderer->render(t_c_ns, frame);
  // The renderer redraws a known buffer incrementally; a fresh message's buffer is freed by its
  // last subscriber and a later one may get the same address, so it must not stay known.
  if (shared) view.renderer->forget(frame);
  view.render_ns += nowNs() - render_start_ns;
  const int64_t stamp_ns = schedule.stampNs(k, jitter_stream);
  sleepUntilNs(stamp_ns);  // returns at once when already late
  view.info.header.stamp = rosTimeFromNs(stamp_ns);
  const uint32_t seq = view.seq++;
  const int64_t publish_start_ns = nowNs();
  if (publish_log_) publish_log_->record(view.log_id, stamp_ns, t_c_ns, publish_start_ns);
  if (shared) {
    shared->header.seq = seq;
    shared->header.stamp = view.info.header.stamp;
    view.image_pub.publish(shared);  // not written again: subscribers may hold it
  } else {
    wire->setHeader(seq, view.info.header.stamp);
    view.image_pub.publish(*wire);
  }
  view.info_pub.publish(view.info);
  view.publish_ns += nowNs() - publish_start_ns;
}

void CameraSimNode::publishCompressed(const CameraStream& stream, CameraView& view, int64_t k,
                                      int jitter_stream) {
  const FrameSchedule& schedule = *stream.schedule;
  const int64_t t_c_ns = schedule.captureTimeNs(k);
  const int64_t render_start_ns = nowNs();
  int64_t pixel_ns = t_c_ns;  // what the pixels show: t_c, except for a replayed frame
  int32_t loop_index = -1;
  const std::vector<uint8_t>* jpeg = &view.jpeg;
  if (view.replay) {
    loop_index = view.replay->loopIndex(k);
    pixel_ns = view.replay->frame(loop_index).pixel_time_ns;
    jpeg = &view.replay->frame(loop_index).jpeg;
  } else {
    if (view.render_buffer.empty()) view.render_buffer.create(view.height_px, view.width_px, CV_8UC3);
    view.renderer->render(t_c_ns, view.render_buffer);
    encodeJpeg(view.render_buffer, jpeg_quality_, &view.jpeg);
  }
  view.render_ns += nowNs() - render_start_ns;
  const int64_t stamp_ns = schedule.stampNs(k, jitter_stream);
  sleepUntilNs(stamp_ns);  // returns at once when already late
  view.info.header.stamp = rosTimeFromNs(stamp_ns);
  const uint32_t seq = view.seq++;
  const int64_t publish_start_ns = nowNs();
  if (publish_log_) {
    publish_log_->record(view.log_id, stamp_ns, t_c_ns, publish_start_ns, pixel_ns, loop_index);
  }
  if (!view.replay_wire.empty()) {
    // Serialized once; only the header changes. A buffer still in a send queue from the last
    // pass of the loop (a slow subscriber) is left to it and replaced by a copy.
    WireCompressedImage& wire = view.replay_wire[static_cast<size_t>(loop_index)];
    if (wire.inUse()) wire = wire.copy();
    wire.setHeader(seq, view.info.header.stamp);
    view.image_pub.publish(wire);
  } else {
    // A fresh message, never touched after publish(): nodelet subscribers receive it itself.
    auto message = boost::make_shared<sensor_msgs::CompressedImage>();
    message->header.seq = seq;
    message->header.stamp = view.info.header.stamp;
    message->header.frame_id = view.info.header.frame_id;
    message->format = kJpegFormat;
    message->data = *jpeg;
    view.image_pub.publish(message);
  }
  view.info_pub.publish(view.info);
  view.publish_ns += nowNs() - publish_start_ns;
}

void CameraSimNode::logRates(const ros::WallTimerEvent&) {
  const ros::WallTime now = ros::WallTime::now();
  const double elapsed_s = (now - last_rate_log_).toSec();
  std::string line;
  size_t i = 0;
  for (const auto& stream : streams_) {
    for (const auto& view : stream->views) {
      if (last_totals_.size() <= i) last_totals_.push_back({0, 0, 0});
      std::array<int64_t, 3>& last = last_totals_[i++];
      const std::array<int64_t, 3> totals{view->published.load(), view->render_ns.load(),
                                          view->publish_ns.load()};
      const double frames = static_cast<double>(std::max<int64_t>(1, totals[0] - last[0]));
      char text[200];
      std::snprintf(text, sizeof(text),
                    "%s %.1f Hz (%lld dropped, render %.2f ms, publish %.2f ms per frame); ",
                    view->name.c_str(), (totals[0] - last[0]) / elapsed_s,
                    static_cast<long long>(view->dropped.load()), (totals[1] - last[1]) * 1e-6 / frames,
                    (totals[2] - last[2]) * 1e-6 / frames);
      line += text;
      last = totals;
    }
  }
  ROS_INFO("camera_sim: %s", line.c_str());
  if (publish_log_) publish_log_->flush();
  last_rate_log_ = now;
}

void CameraSimNode::start() {
  last_rate_log_ = ros::WallTime::now();
  running_ = true;
  for (size_t s = 0; s < streams_.size(); ++s) {
    for (size_t v = 0; v < streams_[s]->views.size(); ++v) {
      // each camera draws its own jitter: left and right of one frame pair differ
      threads_.emplace_back(&CameraSimNode::cameraLoop, this, std::cref(*streams_[s]),
                            std::ref(*streams_[s]->views[v]), static_cast<int>(s * 8 + v));
    }
  }
}

void CameraSimNode::stop() {
  running_ = false;
  for (std::thread& thread : threads_) thread.join();
  if (!threads_.empty() && publish_log_) publish_log_->flush();
  threads_.clear();
  rate_timer_.stop();
}

void CameraSimNode::run() {
  start();
  ros::spin();
  stop();
}

}  // namespace sim
}  // namespace surgsync
