// rostest node for sim_topics.test: every simulated topic has the dVRK name and type and runs at
// its rate. C++ because rospy cannot keep up with ~30 kHz of kinematics messages.
// Rates are judged on header stamps (the publisher's schedule: median stamp step = 1 / rate) and
// on arrival counts with a loose floor, so a loaded 2-core machine does not fail the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>

#include <ros/ros.h>
#include <topic_tools/shape_shifter.h>

#include "surgsync/sim/dvrk_topics.h"
#include "surgsync/sim/header_stamp.h"
#include "surgsync/sim/param_helpers.h"
#include "surgsync/sim/trajectory.h"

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

std::map<std::string, Expected> expectedTopics(ros::NodeHandle& pnh) {
  const std::optional<std::vector<Arm>> arms =
      parseArmList(readParam<std::string>(pnh, "arms", "PSM1 PSM2 PSM3 ECM"), "arms");
  const double arm_rate_hz = readParam<double>(pnh, "rate_hz", 1000.0);
  const double stereo_hz = readParam<double>(pnh, "stereo_rate_hz", 60.0);
  const double side_hz = readParam<double>(pnh, "side_rate_hz", 30.0);
  std::map<std::string, Expected> expected;
  for (Arm arm : *arms) {
    const ArmSpec& spec = armSpec(arm);
    for (const ArmTopicSpec& topic : kArmTopics) {
      if (topic.psm_only && !spec.is_psm) continue;
      const char* type = topic.type == ArmTopicType::kJointState      ? "sensor_msgs/JointState"
                         : topic.type == ArmTopicType::kCartesianPose ? "geometry_msgs/PoseStamped"
                                                                      : "geometry_msgs/TwistStamped";
      expected[std::string("/") + spec.name + "/" + topic.name] = {type, arm_rate_hz};
    }
    if (spec.is_psm) expected[contactTopic(spec.name)] = {"sensor_msgs/Joy", 0.0};
  }
  for (const auto& [base, hz] : {std::pair<std::string, double>{"/endoscope/left", stereo_hz},
                                 {"/endoscope/right", stereo_hz}, {"/side", side_hz}}) {
    expected[base + "/image_raw"] = {"sensor_msgs/Image", hz};
    expected[base + "/camera_info"] = {"sensor_msgs/CameraInfo", hz};
  }
  return expected;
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

TEST(SimTopics, NamesTypesAndRatesMatchTheDvrkTable) {
  ros::NodeHandle nh, pnh("~");
  const std::map<std::string, Expected> expected = expectedTopics(pnh);
  const double window_s = readParam<double>(pnh, "window_s", 4.0);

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
  ros::WallDuration(1.5).sleep();  // connections up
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
      if (r.count > 0) EXPECT_EQ(r.type, e.type) << name;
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
