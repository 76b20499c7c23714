#include "surgsync/recorder/stream_table.h"

#include <algorithm>

namespace surgsync {
namespace recorder {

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
      if (!dvrk::armHasTopic(arm, row)) continue;
      StreamSpec spec;
      spec.id = arm + "/" + row.topic_suffix;
      spec.topic = dvrk::armTopicName(arm, row);
      spec.kind = row.kind;
      spec.arm = arm;
      spec.arm_row = &row;
      spec.required = true;
      spec.file_stem = dvrk::flatFileStem(spec.id);
      add(spec);
    }
  }
  for (const std::string& arm : selection.contact_arms) {
    StreamSpec spec;
    spec.id = arm + "/contact";
    spec.topic = dvrk::contactStateTopic(arm);
    spec.kind = SampleKind::kContact;
    spec.arm = arm;
    spec.required = false;
    spec.file_stem = dvrk::flatFileStem(spec.id);
    add(spec);
  }
  return streams;
}

}  // namespace recorder
}  // namespace surgsync
