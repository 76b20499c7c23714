// rostest node for sim_topics.test: every simulated topic has the dVRK name and type and runs at
// its rate. C++ because rospy cannot keep up with ~30 kHz of kinematics messages.
// The expected names and types are written out here from the dVRK's own interface (dVRK 2.2+ CRTK
// naming, as the dVRK's ROS interface documents it), not taken from the simulator's topic table:
// a topic the simulator misnames, mistypes or forgets fails, whatever its table says.
// Rates are judged on header stamps (the publisher's schedule: median stamp step = 1 / rate) and
// on arrival counts with a loose floor, so a loaded 2-core machine does not fail the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <ros/ros.h>
#include <topic_tools/shape_shifter.h>

#include "surgsync/sim/header_stamp.h"

namespace surgsync {
namespace sim {
namespace {

struct Expected {
  std::string type;
  double rate_hz;  // 0: event topic (no rate)
};

struct Received {
  std::string type;  // as the connection reports it
  std::vector<int64_t> stamps_ns;
  int64_t count = 0;
};

// The arms sim_topics.test starts (its `arms` launch argument).
const std::vector<std::string> kArms = {"PSM1", "PSM2", "PSM3", "ECM"};

// Per-arm topics of the dVRK ROS bridge (/<ARM>/<name>) that surgsync records, with their types
// (cp: PoseStamped since dVRK 2.2, the simulator's default cp_message_type).
struct DvrkArmTopic {
  const char* name;
  const char* type;
  bool psm_only;
};
const std::vector<DvrkArmTopic> kRecordedArmTopics = {
    {"measured_js", "sensor_msgs/JointState", false},
    {"setpoint_js", "sensor_msgs/JointState", false},
    {"measured_cp", "geometry_msgs/PoseStamped", false},
    {"setpoint_cp", "geometry_msgs/PoseStamped", false},
    {"local/measured_cp", "geometry_msgs/PoseStamped", false},
    {"measured_cv", "geometry_msgs/TwistStamped", false},
    {"jaw/measured_js", "sensor_msgs/JointState", true},
    {"jaw/setpoint_js", "sensor_msgs/JointState", true},
};
// dVRK arm topics surgsync does not record: the simulator need not publish them, but one it does
// publish must have the dVRK's name and type.
const std::vector<DvrkArmTopic> kOtherArmTopics = {
    {"local/setpoint_cp", "geometry_msgs/PoseStamped", false},
    {"body/measured_cf", "geometry_msgs/WrenchStamped", false},
    {"spatial/measured_cf", "geometry_msgs/WrenchStamped", false},
    {"operating_state", "crtk_msgs/OperatingState", false},
};

bool isPsm(const std::string& arm) { return arm.rfind("PSM", 0) == 0; }

std::map<std::string, Expected> expectedTopics(ros::NodeHandle& pnh) {
  double arm_rate_hz = 1000.0, stereo_hz = 60.0, side_hz = 30.0;
  pnh.param("rate_hz", arm_rate_hz, arm_rate_hz);
  pnh.param("stereo_rate_hz", stereo_hz, stereo_hz);
  pnh.param("side_rate_hz", side_hz, side_hz);
  std::map<std::string, Expected> expected;
  for (const std::string& arm : kArms) {
    for (const DvrkArmTopic& topic : kRecordedArmTopics) {
      if (topic.psm_only && !isPsm(arm)) continue;
      expected["/" + arm + "/" + topic.name] = {topic.type, arm_rate_hz};
    }
    // The contact sensor's digital input: an event on change (IO namespace IO/<io name>/).
    if (isPsm(arm)) expected["/IO/IO1/" + arm + "_contact"] = {"sensor_msgs/Joy", 0.0};
  }
  // gscam-style cameras, one namespace per camera of the rig.
  for (const auto& [base, hz] : {std::pair<std::string, double>{"/endoscope/left", stereo_hz},
                                 {"/endoscope/right", stereo_hz}, {"/side", side_hz}}) {
    expected[base + "/image_raw"] = {"sensor_msgs/Image", hz};
    expected[base + "/camera_info"] = {"sensor_msgs/CameraInfo", hz};
  }
  return expected;
}

// Every name and type the dVRK (and the camera rig) may publish under the simulated namespaces.
std::map<std::string, std::string> dvrkNamesAndTypes(const std::map<std::string, Expected>& recorded) {
  std::map<std::string, std::string> all;
  for (const auto& [name, e] : recorded) all[name] = e.type;
  for (const std::string& arm : kArms) {
    for (const DvrkArmTopic& topic : kOtherArmTopics) all["/" + arm + "/" + topic.name] = topic.type;
  }
  return all;
}

bool inSimulatedNamespace(const std::string& name) {
  for (const std::string& arm : kArms) {
    if (name.rfind("/" + arm + "/", 0) == 0) return true;
  }
  return name.rfind("/IO/", 0) == 0 || name.rfind("/endoscope/", 0) == 0 || name.rfind("/side/", 0) == 0;
}

int64_t medianStepNs(std::vector<int64_t> stamps) {
  std::sort(stamps.begin(), stamps.end());
  stamps.erase(std::unique(stamps.begin(), stamps.end()), stamps.end());
  std::vector<int64_t> steps;
  for (size_t i = 1; i < stamps.size(); ++i) steps.push_back(stamps[i] - stamps[i - 1]);
  if (steps.empty()) return 0;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  return steps[steps.size() / 2];
}

TEST(SimTopics, NamesTypesAndRatesAreTheDvrkOnes) {
  ros::NodeHandle nh, pnh("~");
  const std::map<std::string, Expected> expected = expectedTopics(pnh);
  double window_s = 4.0;
  pnh.param("window_s", window_s, window_s);

  // 1. Every topic is advertised with the right type.
  std::map<std::string, std::string> advertised;
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  while (ros::WallTime::now() < deadline) {
    ros::master::V_TopicInfo topics;
    ros::master::getTopics(topics);
    for (const auto& info : topics) advertised[info.name] = info.datatype;
    if (std::all_of(expected.begin(), expected.end(),
                    [&](const auto& e) { return advertised.count(e.first) > 0; })) {
      break;
    }
    ros::WallDuration(0.2).sleep();
  }
  for (const auto& [name, e] : expected) {
    ASSERT_EQ(advertised.count(name), 1u) << name << " is not advertised";
    EXPECT_EQ(advertised[name], e.type) << name;
  }
  // Nothing else under the arm, IO and camera namespaces but dVRK names with dVRK types.
  const std::map<std::string, std::string> dvrk = dvrkNamesAndTypes(expected);
  for (const auto& [name, type] : advertised) {
    if (!inSimulatedNamespace(name)) continue;
    const auto known = dvrk.find(name);
    EXPECT_NE(known, dvrk.end()) << name << " (" << type << ") is not a dVRK topic name";
    if (known != dvrk.end()) {
      EXPECT_EQ(type, known->second) << name;
    }
  }

  // 2. Receive everything for a window.
  std::mutex mutex;
  std::map<std::string, Received> received;
  std::vector<ros::Subscriber> subscribers;
  bool measuring = false;
  for (const auto& [name, e] : expected) {
    Received* target = &received[name];
    subscribers.push_back(nh.subscribe<topic_tools::ShapeShifter>(
        name, e.type == "sensor_msgs/Image" ? 10 : 5000,
        [target, &mutex, &measuring](const topic_tools::ShapeShifter::ConstPtr& msg) {
          const std::optional<int64_t> stamp = headerStampNs(*msg);
          std::lock_guard<std::mutex> lock(mutex);
          if (!measuring) return;
          target->type = msg->getDataType();
          ++target->count;
          if (stamp) target->stamps_ns.push_back(*stamp);
        },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
  }
  ros::AsyncSpinner spinner(2);
  spinner.start();
  // Connections up: every subscriber linked to its publisher (polled, with a deadline).
  const ros::WallTime connect_deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  auto connected = [&subscribers] {
    return std::all_of(subscribers.begin(), subscribers.end(),
                       [](const ros::Subscriber& s) { return s.getNumPublishers() > 0; });
  };
  while (!connected() && ros::WallTime::now() < connect_deadline) ros::WallDuration(0.05).sleep();
  for (const ros::Subscriber& s : subscribers) {
    ASSERT_GT(s.getNumPublishers(), 0u) << s.getTopic() << ": no connection to its publisher in 30 s";
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    measuring = true;
  }
  ros::WallDuration(window_s).sleep();
  {
    std::lock_guard<std::mutex> lock(mutex);
    measuring = false;
  }
  spinner.stop();

  // 3. Stamps on the publisher's schedule, arrivals not far below it.
  for (const auto& [name, e] : expected) {
    const Received& r = received[name];
    if (e.rate_hz == 0.0) {
      if (r.count > 0) {
        EXPECT_EQ(r.type, e.type) << name;
      }
      continue;  // an event input: published on change only
    }
    ASSERT_GT(r.count, 0) << name << " received nothing in " << window_s << " s";
    EXPECT_EQ(r.type, e.type) << name;
    const double period_ns = 1e9 / e.rate_hz;
    EXPECT_NEAR(static_cast<double>(medianStepNs(r.stamps_ns)), period_ns, 0.02 * period_ns) << name;
    const double expected_count = e.rate_hz * window_s;
    EXPECT_GT(r.count, 0.5 * expected_count) << name << ": arrivals far below the rate";
    EXPECT_LT(r.count, 1.2 * expected_count + 5) << name << ": more messages than the rate";
    std::printf("%-32s %7lld messages in %.1f s (%.1f Hz arrivals, expected %.1f Hz)\n",
                name.c_str(), static_cast<long long>(r.count), window_s, r.count / window_s, e.rate_hz);
  }
}

}  // namespace
}  // namespace sim
}  // namespace surgsync

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "sim_topics_checks");
  return RUN_ALL_TESTS();
}
