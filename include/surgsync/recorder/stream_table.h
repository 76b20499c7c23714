// The one table of recorded streams. Subscriptions, file names, kinematic JSON keys and time_syn
// keys are all derived from these rows: adding a stream to the recorders means adding one row.
#pragma once

#include <string>
#include <vector>

#include "surgsync/dvrk/interface.h"

namespace surgsync {
namespace recorder {

// The arm rows, the message kind and the arm list are the dVRK interface table's
// (surgsync/dvrk/interface.h), shared with the simulator; these names keep the recorders' code
// short. SampleKind is dvrk::MessageKind, not an enum of its own.
using SampleKind = dvrk::MessageKind;
using dvrk::ArmBlock;
using dvrk::armBlockName;
using dvrk::ArmTopicRow;
using dvrk::armTopicTable;
using dvrk::isKnownArm;
using dvrk::isPsm;
using dvrk::joinTopic;
using dvrk::knownArms;

enum class CameraId { kLeft, kRight, kSide };

struct CameraRow {
  CameraId id;
  const char* name;              // "left": stream id, raw-log video stem, calibration file stem
  bool on_side_rig;              // topic under side_ns (else under camera_ns)
  const char* topic_prefix;      // inside the rig namespace: "left/" -> <ns>/left/image_raw
  const char* online_image_dir;  // raw clip folder, online variant
  const char* offline_image_dir; // raw clip folder, offline variant (side camera: image/side1)
  const char* raw_video_stem;    // offline raw log: <raw>/<stem>.<ext>
  const char* stamp_key;         // time_syn key
};

const std::vector<CameraRow>& cameraTable();

// How a camera's images arrive (image_transport's names): kRaw, sensor_msgs/Image on
// <ns>/<camera>/image_raw; kCompressed, JPEG sensor_msgs/CompressedImage on
// <ns>/<camera>/image_raw/compressed (an MJPEG grabber, or image_transport's compressed plugin).
enum class ImageTransport { kRaw, kCompressed };
const char* imageTransportName(ImageTransport transport);  // "raw", "compressed"
// "raw" / "compressed" -> the value; false for anything else.
bool parseImageTransport(const std::string& text, ImageTransport* out);
const CameraRow& cameraRow(CameraId id);

// Which streams a recording uses (set from parameters by RecorderConfig).
struct StreamSelection {
  std::vector<std::string> arms{"PSM1", "PSM2", "ECM"};
  std::string camera_ns = "/endoscope";
  bool mono = false;                     // no right camera
  bool side_camera = false;
  std::string side_ns = "/side";
  std::vector<std::string> contact_arms;  // PSMs with a contact sensor: /<PSM>/contact
  ImageTransport image_transport = ImageTransport::kRaw;       // the stereo cameras
  ImageTransport side_image_transport = ImageTransport::kRaw;  // the side camera
};

// One concrete stream of a recording, derived from a table row and the selection.
struct StreamSpec {
  int index = 0;          // position in the stream vector; the left camera is always 0
  std::string id;         // unique: "left", "PSM1/measured_js", "PSM1/contact"
  std::string topic;      // absolute topic name
  SampleKind kind = SampleKind::kImage;
  std::string arm;        // empty for cameras
  const ArmTopicRow* arm_row = nullptr;     // set for arm topics
  const CameraRow* camera_row = nullptr;    // set for cameras
  std::string info_topic;                   // cameras: <ns>/.../camera_info
  ImageTransport image_transport = ImageTransport::kRaw;  // cameras: how `topic` carries images
  bool required = true;   // false: side camera and contact (optional, may be absent)
  std::string file_stem;  // flat file name for per-topic logs: "PSM1_local_measured_cp", "left"
};

// Streams in a fixed order: cameras (left first), then per arm its table rows, then contact.
std::vector<StreamSpec> buildStreams(const StreamSelection& selection);

}  // namespace recorder
}  // namespace surgsync
