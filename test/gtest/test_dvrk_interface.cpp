// The simulator and the recorders agree on the dVRK interface (surgsync/dvrk/interface.h): every
// topic the simulator publishes for an arm is one the recorders subscribe, with the same message
// kind, and the recorders subscribe nothing the simulator leaves out; both know the same arms; the
// contact input the simulator publishes is the one contact_bridge reads, and the state it writes is
// the one the recorders subscribe.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include <yaml-cpp/yaml.h>

#include "surgsync/dvrk/interface.h"
#include "surgsync/recorder/stream_table.h"
#include "surgsync/sim/dvrk_topics.h"
#include "surgsync/sim/trajectory.h"

namespace dvrk = surgsync::dvrk;
namespace rec = surgsync::recorder;
namespace sim = surgsync::sim;

namespace {

std::string replaced(std::string format, const std::string& psm) {
  const std::string key = "{psm}";
  const size_t at = format.find(key);
  if (at != std::string::npos) format.replace(at, key.size(), psm);
  return format;
}

}  // namespace

TEST(DvrkInterface, TableRowsAreIndexedByTheirId) {
  for (size_t i = 0; i < dvrk::kArmTopicCount; ++i) {
    EXPECT_EQ(static_cast<size_t>(dvrk::armTopicTable()[i].id), i);
    EXPECT_NE(dvrk::armTopicTable()[i].kind, dvrk::MessageKind::kImage);
    EXPECT_NE(dvrk::armTopicTable()[i].kind, dvrk::MessageKind::kContact);
  }
  EXPECT_STREQ(dvrk::armTopicRow(dvrk::ArmTopic::kLocalMeasuredCp).topic_suffix, "local/measured_cp");
}

TEST(DvrkInterface, KindCodesAreTheRawLogFormats) {
  // docs/raw_log_format.md: message_type 1 JointState, 2 Pose, 3 Twist, 4 Contact.
  EXPECT_EQ(static_cast<uint16_t>(dvrk::MessageKind::kJointState), 1);
  EXPECT_EQ(static_cast<uint16_t>(dvrk::MessageKind::kPose), 2);
  EXPECT_EQ(static_cast<uint16_t>(dvrk::MessageKind::kTwist), 3);
  EXPECT_EQ(static_cast<uint16_t>(dvrk::MessageKind::kContact), 4);
  EXPECT_STREQ(dvrk::messageKindName(dvrk::MessageKind::kJointState), "joint_state");
}

TEST(DvrkInterface, SimulatorAndRecordersKnowTheSameArms) {
  ASSERT_EQ(sim::armSpecs().size(), dvrk::knownArms().size());
  for (size_t i = 0; i < sim::armSpecs().size(); ++i) {
    const sim::ArmSpec& spec = sim::armSpecs()[i];
    EXPECT_EQ(spec.name, dvrk::knownArms()[i]);
    EXPECT_EQ(spec.is_psm, dvrk::isPsm(spec.name)) << spec.name;
    EXPECT_EQ(sim::armFromName(dvrk::knownArms()[i]), spec.arm);
  }
}

TEST(DvrkInterface, EveryPublishedArmTopicIsSubscribedWithTheSameKind) {
  for (const sim::ArmSpec& spec : sim::armSpecs()) {
    rec::StreamSelection selection;
    selection.arms = {spec.name};
    selection.contact_arms.clear();
    std::map<std::string, dvrk::MessageKind> subscribed;
    for (const rec::StreamSpec& stream : rec::buildStreams(selection)) {
      if (stream.arm == spec.name) subscribed[stream.topic] = stream.kind;
    }
    std::map<std::string, dvrk::MessageKind> published;
    for (const sim::PlannedTopic& topic : sim::plannedTopics(spec)) {
      if (topic.row) published[topic.name] = topic.kind;
    }
    EXPECT_EQ(published, subscribed) << spec.name;
    EXPECT_EQ(published.size(), spec.is_psm ? 8u : 6u) << spec.name;
  }
}

TEST(DvrkInterface, ContactInputReachesTheRecordersThroughTheBridge) {
  const YAML::Node bridge = YAML::LoadFile(std::string(SURGSYNC_SOURCE_DIR) + "/config/contact_bridge.yaml");
  for (const sim::ArmSpec& spec : sim::armSpecs()) {
    const std::vector<sim::PlannedTopic> planned = sim::plannedTopics(spec);
    const bool has_input = !planned.empty() && planned.back().row == nullptr;
    EXPECT_EQ(has_input, spec.is_psm) << spec.name;
    if (!has_input) continue;
    EXPECT_EQ(planned.back().kind, dvrk::MessageKind::kContact);
    EXPECT_EQ(planned.back().name, replaced(bridge["input_topic_format"].as<std::string>(), spec.name));
    rec::StreamSelection selection;
    selection.arms = {spec.name};
    selection.contact_arms = {spec.name};
    const std::vector<rec::StreamSpec> streams = rec::buildStreams(selection);
    ASSERT_EQ(streams.back().kind, dvrk::MessageKind::kContact);
    EXPECT_EQ(streams.back().topic, replaced(bridge["output_topic_format"].as<std::string>(), spec.name));
  }
}

TEST(DvrkInterface, OneListSplitting) {
  EXPECT_EQ(dvrk::splitList("PSM1, PSM2 ECM,,"), (std::vector<std::string>{"PSM1", "PSM2", "ECM"}));
  EXPECT_TRUE(dvrk::splitList(" , ").empty());
}
