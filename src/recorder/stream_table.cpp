#include "surgsync/recorder/stream_table.h"

#include <algorithm>

namespace surgsync {
namespace recorder {

const char* armBlockName(ArmBlock block) {
  switch (block) {
    case ArmBlock::kMeasured: return "measured_data";
    case ArmBlock::kSetpoint: return "setpoint_data";
    case ArmBlock::kJaw: return "jaw";
  }
  return "";
}

const std::vector<ArmTopicRow>& armTopicTable() {
  static const std::vector<ArmTopicRow> table = {
      {"measured_js", SampleKind::kJointState, ArmBlock::kMeasured, "measured_js",
       "measured_js_stamp", false},
      {"measured_cp", SampleKind::kPose, ArmBlock::kMeasured, "measured_cp", "measured_cp_stamp",
       false},
      {"measured_cv", SampleKind::kTwist, ArmBlock::kMeasured, "measured_cv", "measured_cv_stamp",
       false},
      {"local/measured_cp", SampleKind::kPose, ArmBlock::kMeasured, "local_measured_cp",
       "local_measured_cp_stamp", false},
      {"setpoint_js", SampleKind::kJointState, ArmBlock::kSetpoint, "setpoint_js",
       "setpoint_js_stamp", false},
      {"setpoint_cp", SampleKind::kPose, ArmBlock::kSetpoint, "setpoint_cp", "setpoint_cp_stamp",
       false},
      {"jaw/measured_js", SampleKind::kJointState, ArmBlock::kJaw, "measured_data",
       "measured_stamp", true},
      {"jaw/setpoint_js", SampleKind::kJointState, ArmBlock::kJaw, "setpoint_data",
       "setpoint_stamp", true},
  };
  return table;
}

const std::vector<CameraRow>& cameraTable() {
  static const std::vector<CameraRow> table = {
      {CameraId::kLeft, "left", false, "left/", "image/left", "image/left", "left",
       "image_left_stamp"},
      {CameraId::kRight, "right", false, "right/", "image/right", "image/right", "right",
       "image_right_stamp"},
      {CameraId::kSide, "side", true, "", "image/side", "image/side1", "side1",
       "side_image_1_stamp"},
  };
  return table;
}

const char* imageTransportName(ImageTransport transport) {
  return transport == ImageTransport::kCompressed ? "compressed" : "raw";
}

bool parseImageTransport(const std::string& text, ImageTransport* out) {
  if (text == "raw") {
    *out = ImageTransport::kRaw;
  } else if (text == "compressed") {
    *out = ImageTransport::kCompressed;
  } else {
    return false;
  }
  return true;
}

const CameraRow& cameraRow(CameraId id) {
  for (const CameraRow& row : cameraTable()) {
    if (row.id == id) return row;
  }
  return cameraTable().front();
}

const std::vector<std::string>& knownArms() {
  static const std::vector<std::string> arms = {"PSM1", "PSM2", "PSM3", "ECM"};
  return arms;
}

bool isKnownArm(const std::string& arm) {
  const auto& arms = knownArms();
  return std::find(arms.begin(), arms.end(), arm) != arms.end();
}

bool isPsm(const std::string& arm) { return arm.rfind("PSM", 0) == 0 && isKnownArm(arm); }

std::string joinTopic(const std::string& ns, const std::string& name) {
  std::string out = ns;
  if (out.empty() || out.front() != '/') out.insert(out.begin(), '/');
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  if (out != "/") out += '/';
  std::string tail = name;
  while (!tail.empty() && tail.front() == '/') tail.erase(tail.begin());
  return out + tail;
}

namespace {

std::string flatName(const std::string& text) {
  std::string out = text;
  std::replace(out.begin(), out.end(), '/', '_');
  return out;
}

}  // namespace

std::vector<StreamSpec> buildStreams(const StreamSelection& selection) {
  std::vector<StreamSpec> streams;
  auto add = [&streams](StreamSpec spec) {
    spec.index = static_cast<int>(streams.size());
    streams.push_back(std::move(spec));
  };
  for (const CameraRow& row : cameraTable()) {
    if (row.id == CameraId::kRight && selection.mono) continue;
    if (row.id == CameraId::kSide && !selection.side_camera) continue;
    const std::string& ns = row.on_side_rig ? selection.side_ns : selection.camera_ns;
    StreamSpec spec;
    spec.id = row.name;
    spec.image_transport = row.on_side_rig ? selection.side_image_transport : selection.image_transport;
    // image_transport's naming: the compressed form of <camera>/image_raw is a subtopic of it.
    spec.topic = joinTopic(ns, std::string(row.topic_prefix) + "image_raw" +
                                   (spec.image_transport == ImageTransport::kCompressed ? "/compressed" : ""));
    spec.info_topic = joinTopic(ns, std::string(row.topic_prefix) + "camera_info");
    spec.kind = SampleKind::kImage;
    spec.camera_row = &row;
    spec.required = row.id != CameraId::kSide;
    spec.file_stem = row.name;
    add(spec);
  }
  for (const std::string& arm : selection.arms) {
    for (const ArmTopicRow& row : armTopicTable()) {
      if (row.psm_only && !isPsm(arm)) continue;
      StreamSpec spec;
      spec.id = arm + "/" + row.topic_suffix;
      spec.topic = joinTopic(arm, row.topic_suffix);
      spec.kind = row.kind;
      spec.arm = arm;
      spec.arm_row = &row;
      spec.required = true;
      spec.file_stem = flatName(spec.id);
      add(spec);
    }
  }
  for (const std::string& arm : selection.contact_arms) {
    StreamSpec spec;
    spec.id = arm + "/contact";
    spec.topic = joinTopic(arm, "contact");
    spec.kind = SampleKind::kContact;
    spec.arm = arm;
    spec.required = false;
    spec.file_stem = flatName(spec.id);
    add(spec);
  }
  return streams;
}

}  // namespace recorder
}  // namespace surgsync
