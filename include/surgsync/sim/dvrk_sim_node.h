// dvrk_sim: stands in for `dvrk_console_json -p 0.001`. Publishes each arm's CRTK topics on the
// controller's schedule (header.stamp = the sample's scheduled time; when the loop falls behind
// it catches up in a burst of overdue samples, each with its own scheduled stamp), the simulated
// contact digital inputs, and optionally a publish log. Parameters: config/sim.yaml.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include "surgsync/sim/dvrk_topics.h"
#include "surgsync/sim/publish_log.h"
#include "surgsync/sim/schedule.h"
#include "surgsync/sim/tissue_contact.h"
#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

class DvrkSimNode {
 public:
  DvrkSimNode(ros::NodeHandle nh, ros::NodeHandle private_nh);
  // Reads every ~parameter; false (after one FATAL line) when a value is unusable.
  bool configure();
  void run();

 private:
  struct SimulatedArm {
    const ArmSpec* spec;
    ArmTrajectory trajectory;
    std::array<ros::Publisher, kArmTopicCount> publishers;  // indexed by ArmTopic
    std::array<uint32_t, kArmTopicCount> log_ids{};
    sensor_msgs::JointState joint_msg;
    sensor_msgs::JointState jaw_msg;
    std::optional<TissueContact> contact;
    ros::Publisher contact_publisher;
    uint32_t contact_log_id = 0;
    int64_t published_samples = 0;
  };

  // The fault injection parameters (jitter_ms, burst_*, pause_*, zero_stamp_*) into faults_.
  bool configureFaults();
  // Advertises the arm's topics of the dVRK interface table and names them in *log_topics.
  void advertiseArm(SimulatedArm& arm, std::vector<std::string>* log_topics);
  ros::Publisher advertiseKind(dvrk::MessageKind kind, const std::string& name);
  void publishSample(SimulatedArm& arm, int64_t k, int64_t sample_ns);
  void publishJointState(SimulatedArm& arm, ArmTopic topic, sensor_msgs::JointState& msg,
                         int64_t stamp_ns, int64_t sample_ns);
  void publishPose(SimulatedArm& arm, ArmTopic topic, const Pose& pose, int64_t stamp_ns,
                   int64_t sample_ns);
  void publishContact(SimulatedArm& arm, bool touching, int64_t sample_ns);
  void logRate(int64_t now_ns, int64_t k);
  void record(uint32_t log_id, int64_t stamp_ns, int64_t sample_ns);

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  double rate_hz_ = 1000.0;
  uint64_t seed_ = kDefaultSeed;
  OperatorProfile operator_profile_;  // ~operator_profile, ~operator_seed
  bool publish_transform_ = false;
  int64_t setpoint_lead_ns_ = 0;
  bool contact_fill_stamp_ = false;
  double rate_log_period_s_ = 5.0;
  KinematicsFaults faults_;
  std::optional<KinematicsSchedule> schedule_;
  std::vector<SimulatedArm> arms_;
  std::unique_ptr<PublishLogWriter> publish_log_;
  // rate log
  int64_t last_log_ns_ = 0;
  int64_t last_log_k_ = 0;
  int64_t max_lag_ns_ = 0;
};

}  // namespace sim
}  // namespace surgsync
