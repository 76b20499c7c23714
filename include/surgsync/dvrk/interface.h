// The one table of the dVRK interface (the dVRK 2.2+ CRTK topics of each arm): which topics an arm
// has, the message kind of each, where its values go in the raw clip and the name of its files.
// The recorders subscribe from it (recorder/stream_table.h builds concrete streams from these
// rows), the simulator advertises and publishes from it (sim/dvrk_sim_node.cpp), and
// test_dvrk_interface checks that both agree. No ROS: a plain library, surgsync_dvrk.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace surgsync {
namespace dvrk {

// The one message-kind enum of the C++ code (recorders, raw log, simulator). The values are the
// raw kinematic log's on-disk message_type codes (docs/raw_log_format.md: JointState 1, Pose 2,
// Twist 3, Contact 4), so the file format needs no enum of its own; images are never in that log.
enum class MessageKind : uint16_t { kJointState = 1, kPose = 2, kTwist = 3, kContact = 4, kImage = 5 };
// "joint_state", "pose", "twist", "contact", "image" (the raw log's meta/streams.json "kind").
const char* messageKindName(MessageKind kind);

// The per-arm topics, in table order (the order of the recorders' streams and files).
enum class ArmTopic {
  kMeasuredJs,
  kMeasuredCp,
  kMeasuredCv,
  kLocalMeasuredCp,
  kSetpointJs,
  kSetpointCp,
  kJawMeasuredJs,
  kJawSetpointJs,
};
constexpr size_t kArmTopicCount = 8;

// Where a per-arm topic sits in the raw clip's kinematic/<ARM>/<i>.json and time_syn/<i>.json.
enum class ArmBlock { kMeasured, kSetpoint, kJaw };
// The block's key in the raw clip JSON: "measured_data", "setpoint_data", "jaw".
const char* armBlockName(ArmBlock block);

struct ArmTopicRow {
  ArmTopic id;
  const char* topic_suffix;  // relative to /<ARM>/, e.g. "local/measured_cp"
  MessageKind kind;          // kPose: PoseStamped (dVRK 2.2+) or TransformStamped (older)
  ArmBlock block;
  const char* json_key;      // key in the block: "local_measured_cp"; jaw rows: "measured_data"
  const char* stamp_key;     // key in time_syn's block: "local_measured_cp_stamp"
  bool psm_only;             // the jaw: PSMs only
};

// Every row, indexed by ArmTopic (armTopicTable()[static_cast<size_t>(id)].id == id).
const std::array<ArmTopicRow, kArmTopicCount>& armTopicTable();
const ArmTopicRow& armTopicRow(ArmTopic id);

// The dVRK arms, in the order the simulator's sim::Arm enumerates them, and which are PSMs.
const std::vector<std::string>& knownArms();
bool isKnownArm(const std::string& arm);
bool isPsm(const std::string& arm);
// Whether `arm` has the row's topic (the jaw rows only on PSMs).
bool armHasTopic(const std::string& arm, const ArmTopicRow& row);
// "/PSM1/local/measured_cp".
std::string armTopicName(const std::string& arm, const ArmTopicRow& row);
// A stream id ("PSM1/local/measured_cp") as a flat file stem ("PSM1_local_measured_cp").
std::string flatFileStem(const std::string& stream_id);

// The contact sensor of a PSM as the dVRK console publishes it: a digital input event
// (sensor_msgs/Joy) on /IO/IO1/<PSM>_contact. The simulator publishes it; contact_bridge turns it
// into the latched /<PSM>/contact state the recorders subscribe (contactStateTopic).
std::string contactInputTopic(const std::string& arm);
std::string contactStateTopic(const std::string& arm);

// The one list splitting of names: "PSM1, PSM2 ECM" -> {"PSM1", "PSM2", "ECM"} (commas and
// whitespace separate; empty items dropped). Used for ~arms, ~contact_arms, ~topics, CLI lists.
std::vector<std::string> splitList(const std::string& text);

// Joins a namespace and a relative name into an absolute topic ("/endoscope" + "left/image_raw").
std::string joinTopic(const std::string& ns, const std::string& name);

}  // namespace dvrk
}  // namespace surgsync
