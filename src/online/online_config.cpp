#include "surgsync/online/online_config.h"

#include <algorithm>
#include <string>

#include "surgsync/online/png_encoder.h"
#include "surgsync/recorder/jpeg.h"

namespace surgsync {
namespace online {

namespace {

// The toolbox stores stamp deltas as int32 ns: every stamp of a frame must be within 2.1 s.
constexpr double kStampWindowMs = 2100.0;

}  // namespace

std::string validateOnlineConfig(const OnlineRecorderConfig& c) {
  const std::string shared = recorder::validateRecorderConfig(c.common);
  if (!shared.empty()) return shared;
  if (!(c.tolerance_ms > 0.0) || c.tolerance_ms > kStampWindowMs) {
    return "~tolerance_ms must be > 0 and <= 2100 (got " + std::to_string(c.tolerance_ms) + ")";
  }
  if (!(c.side_tolerance_ms > 0.0) || c.side_tolerance_ms > kStampWindowMs) {
    return "~side_tolerance_ms must be > 0 and <= 2100";
  }
  if (!(c.contact_max_age_ms > 0.0) || c.contact_max_age_ms > kStampWindowMs) {
    return "~contact_max_age_ms must be > 0 and <= 2100";
  }
  if (c.arrival_wait_ms < 0.0) return "~arrival_wait_ms must be >= 0";
  if (!(c.buffer_span_s > 0.0)) return "~buffer_span must be > 0 s";
  if (!(c.max_stamp_lead_ms > 0.0)) return "~max_stamp_lead_ms must be > 0";
  // A reference may wait arrival_wait + tolerance; the samples around it must still be buffered.
  const double longest_wait_ms = c.arrival_wait_ms + std::max(c.tolerance_ms, c.side_tolerance_ms);
  if (c.buffer_span_s * 1000.0 <= longest_wait_ms) {
    return "~buffer_span (" + std::to_string(c.buffer_span_s) +
           " s) must exceed arrival_wait_ms + the largest tolerance (" +
           std::to_string(longest_wait_ms) + " ms)";
  }
  if (c.queue_size < 1) return "~queue_size must be >= 1";
  if (c.synced_queue_size < 1) return "~synced_queue_size must be >= 1";
  if (c.realtime_priority < 0 || c.realtime_priority > 99) {
    return "~realtime_priority must be 0 (normal scheduling) .. 99";
  }
  if (!c.write && !c.publish_synced) {
    return "~write false needs ~publish_synced true (nothing would be written or published)";
  }
  if (c.writer_threads < 1 || c.writer_threads > 64) return "~writer_threads must be in 1..64";
  if (c.png_compression < 0 || c.png_compression > 9) {
    return "~png_compression must be in 0..9 (0: stored, fastest; 1: default)";
  }
  PngBackend backend;
  if (!parsePngBackend(c.png_encoder, &backend)) {
    return "~png_encoder '" + c.png_encoder + "' is not one of fast | libdeflate | opencv";
  }
  if (c.png_effort < 0 || c.png_effort > 2) {
    return "~png_effort must be in 0..2 (0: stored, 1: fast, 2: best; the fast encoder)";
  }
  if (c.min_png_effort < 0 || c.min_png_effort > c.png_effort) {
    return "~min_png_effort must be in 0..png_effort (" + std::to_string(c.png_effort) + ")";
  }
  recorder::JpegDecodeMethod jpeg_decode;
  if (!recorder::parseJpegDecodeMethod(c.jpeg_decode, &jpeg_decode)) {
    return "~jpeg_decode '" + c.jpeg_decode + "' is not one of fast | accurate";
  }
  if (c.dataset.rfind("online", 0) != 0 || c.dataset.find('/') != std::string::npos) {
    return "~dataset '" + c.dataset + "' must be a folder name starting with 'online'";
  }
  if (!(c.status_period_s > 0.0)) return "~status_period must be > 0 s";
  return "";
}

bool readOnlineConfig(const ros::NodeHandle& nh, OnlineRecorderConfig* config,
                      std::string* error) {
  OnlineRecorderConfig c;
  if (!recorder::readRecorderConfig(nh, &c.common, error)) return false;
  nh.param<double>("tolerance_ms", c.tolerance_ms, c.tolerance_ms);
  nh.param<double>("side_tolerance_ms", c.side_tolerance_ms, c.side_tolerance_ms);
  nh.param<double>("contact_max_age_ms", c.contact_max_age_ms, c.contact_max_age_ms);
  nh.param<double>("arrival_wait_ms", c.arrival_wait_ms, c.arrival_wait_ms);
  nh.param<double>("buffer_span", c.buffer_span_s, c.buffer_span_s);
  nh.param<double>("max_stamp_lead_ms", c.max_stamp_lead_ms, c.max_stamp_lead_ms);
  nh.param<int>("queue_size", c.queue_size, c.queue_size);
  nh.param<int>("writer_threads", c.writer_threads, c.writer_threads);
  nh.param<int>("png_compression", c.png_compression, c.png_compression);
  nh.param<std::string>("png_encoder", c.png_encoder, c.png_encoder);
  nh.param<int>("png_effort", c.png_effort, c.png_effort);
  nh.param<bool>("adaptive_png_effort", c.adaptive_png_effort, c.adaptive_png_effort);
  nh.param<int>("min_png_effort", c.min_png_effort, c.min_png_effort);
  nh.param<std::string>("jpeg_decode", c.jpeg_decode, c.jpeg_decode);
  nh.param<std::string>("dataset", c.dataset, c.dataset);
  nh.param<bool>("write", c.write, c.write);
  nh.param<bool>("publish_synced", c.publish_synced, c.publish_synced);
  nh.param<int>("synced_queue_size", c.synced_queue_size, c.synced_queue_size);
  nh.param<int>("realtime_priority", c.realtime_priority, c.realtime_priority);
  nh.param<double>("status_period", c.status_period_s, c.status_period_s);
  *error = validateOnlineConfig(c);
  if (!error->empty()) return false;
  *config = c;
  return true;
}

}  // namespace online
}  // namespace surgsync
