// The raw logger's parameters and its meta/streams.json entries: no node, no master (also used by
// the stream_table tool and test_config_defaults).
#include <algorithm>
#include <sstream>

#include "surgsync/offline/raw_logger.h"

namespace surgsync {
namespace offline {

using recorder::SampleKind;
using recorder::StreamSpec;

namespace {

// "jaw/measured_js" -> "jaw_measured_js": the key of surgsync.clip.schema.KINEMATIC_TOPICS.
std::string clipTopicOf(const StreamSpec& spec) {
  if (spec.camera_row) return spec.camera_row->name;
  if (!spec.arm_row) return spec.kind == SampleKind::kContact ? "contact" : "";
  std::string key = spec.arm_row->topic_suffix;
  std::replace(key.begin(), key.end(), '/', '_');
  return key;
}

}  // namespace

std::string kinematicLogFile(const StreamSpec& spec) { return "kin/" + spec.file_stem + ".bin"; }

nlohmann::json streamManifestEntry(const StreamSpec& spec, const std::string& codec) {
  nlohmann::json entry = {{"id", spec.id},     {"topic", spec.topic},   {"kind", dvrk::messageKindName(spec.kind)},
                          {"arm", spec.arm},   {"required", spec.required}, {"clip_topic", clipTopicOf(spec)}};
  if (spec.kind == SampleKind::kImage) {
    const std::string stem = spec.camera_row->raw_video_stem;
    const std::optional<VideoCodecInfo> info = findVideoCodec(codec);
    entry["file"] = stem + (info ? info->extension : std::string());
    entry["timetable"] = "meta/" + stem + "_timetable.json";
    entry["codec"] = codec;
    entry["image_transport"] = recorder::imageTransportName(spec.image_transport);
    entry["info_topic"] = spec.info_topic;
  } else {
    entry["file"] = kinematicLogFile(spec);
  }
  return entry;
}

nlohmann::json xmlRpcToJson(XmlRpc::XmlRpcValue& value) {
  switch (value.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool>(value);
    case XmlRpc::XmlRpcValue::TypeInt:
      return static_cast<int>(value);
    case XmlRpc::XmlRpcValue::TypeDouble:
      return static_cast<double>(value);
    case XmlRpc::XmlRpcValue::TypeString:
      return static_cast<std::string>(value);
    case XmlRpc::XmlRpcValue::TypeArray: {
      nlohmann::json out = nlohmann::json::array();
      for (int i = 0; i < value.size(); ++i) out.push_back(xmlRpcToJson(value[i]));
      return out;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      nlohmann::json out = nlohmann::json::object();
      for (auto& member : value) out[member.first] = xmlRpcToJson(member.second);
      return out;
    }
    default:
      return nullptr;
  }
}

bool readRawLoggerOptions(recorder::ParamReader& params, RawLoggerOptions* out, std::string* error) {
  RawLoggerOptions o = *out;
  params.param("codec", &o.encoder.codec);
  params.param("jpeg_quality", &o.encoder.jpeg_quality);
  params.param("queue_size", &o.queue_size);
  params.param("flush_period_ms", &o.flush_period_ms);
  params.param("container_fps", &o.container_fps);
  params.param("status_period_s", &o.status_period_s, "status_period");
  std::ostringstream problem;
  if (!findVideoCodec(o.encoder.codec)) {
    problem << "~codec '" << o.encoder.codec << "' is unknown: use one of " << videoCodecNames();
  } else if (o.encoder.jpeg_quality < 1 || o.encoder.jpeg_quality > 100) {
    problem << "~jpeg_quality must be in 1..100, got " << o.encoder.jpeg_quality;
  } else if (o.queue_size < 1) {
    problem << "~queue_size must be at least 1 frame, got " << o.queue_size;
  } else if (!(o.flush_period_ms > 0.0 && o.flush_period_ms <= 100.0)) {
    problem << "~flush_period_ms must be in (0, 100] (kinematic logs are flushed at least every 100 ms), got "
            << o.flush_period_ms;
  } else if (!(o.container_fps > 0.0)) {
    problem << "~container_fps must be positive, got " << o.container_fps;
  } else if (!(o.status_period_s >= 0.0)) {
    problem << "~status_period_s must be >= 0 s (0: no status lines), got " << o.status_period_s;
  }
  *error = problem.str();
  if (!error->empty()) return false;
  *out = o;
  return true;
}

}  // namespace offline
}  // namespace surgsync
