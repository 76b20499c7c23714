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
  if (!(c.buffer_span_s > 0.0)) return "~buffer_span_s must be > 0 s";
  if (!(c.max_stamp_lead_ms > 0.0)) return "~max_stamp_lead_ms must be > 0";
  // A reference may wait arrival_wait + tolerance; the samples around it must still be buffered.
  const double longest_wait_ms = c.arrival_wait_ms + std::max(c.tolerance_ms, c.side_tolerance_ms);
  if (c.buffer_span_s * 1000.0 <= longest_wait_ms) {
    return "~buffer_span_s (" + std::to_string(c.buffer_span_s) +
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
  // 0 turns the status lines off, as in the raw logger.
  if (!(c.status_period_s >= 0.0)) return "~status_period_s must be >= 0 s (0: no status lines)";
  return "";
}

bool readOnlineConfig(const ros::NodeHandle& private_nh, OnlineRecorderConfig* config,
                      std::string* error) {
  recorder::ParamReader params(private_nh);
  return readOnlineConfig(params, config, error);
}

bool readOnlineConfig(recorder::ParamReader& nh, OnlineRecorderConfig* config, std::string* error) {
  OnlineRecorderConfig c;
  if (!recorder::readRecorderConfig(nh, &c.common, error)) return false;
  nh.param("tolerance_ms", &c.tolerance_ms);
  nh.param("side_tolerance_ms", &c.side_tolerance_ms);
  nh.param("contact_max_age_ms", &c.contact_max_age_ms);
  nh.param("arrival_wait_ms", &c.arrival_wait_ms);
  nh.param("buffer_span_s", &c.buffer_span_s, "buffer_span");
  nh.param("max_stamp_lead_ms", &c.max_stamp_lead_ms);
  nh.param("queue_size", &c.queue_size);
  nh.param("writer_threads", &c.writer_threads);
  nh.param("png_compression", &c.png_compression);
  nh.param("png_encoder", &c.png_encoder);
  nh.param("png_effort", &c.png_effort);
  nh.param("adaptive_png_effort", &c.adaptive_png_effort);
  nh.param("min_png_effort", &c.min_png_effort);
  nh.param("jpeg_decode", &c.jpeg_decode);
  nh.param("dataset", &c.dataset);
  nh.param("write", &c.write);
  nh.param("publish_synced", &c.publish_synced);
  nh.param("synced_queue_size", &c.synced_queue_size);
  nh.param("realtime_priority", &c.realtime_priority);
  nh.param("status_period_s", &c.status_period_s, "status_period");
  *error = validateOnlineConfig(c);
  if (!error->empty()) return false;
  *config = c;
  return true;
}

}  // namespace online
}  // namespace surgsync
