#include "surgsync/sim/dvrk_sim_node.h"

#include <algorithm>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <sensor_msgs/Joy.h>

#include "surgsync/sim/camera_model.h"
#include "surgsync/sim/param_helpers.h"
#include "surgsync/ros_time.h"
#include "surgsync/sim/sim_clock.h"

namespace surgsync {
namespace sim {
namespace {

void fillJoints(const ArmState& state, sensor_msgs::JointState& msg) {
  for (int j = 0; j < state.joint_count; ++j) {
    msg.position[j] = state.position[j];
    msg.velocity[j] = state.velocity[j];
    msg.effort[j] = state.effort[j];
  }
}

void fillJaw(const ArmState& state, sensor_msgs::JointState& msg) {
  msg.position[0] = state.jaw_position_rad;
  msg.velocity[0] = state.jaw_velocity_radps;
  msg.effort[0] = state.jaw_effort;
}

sensor_msgs::JointState makeJointState(const std::vector<std::string>& names,
                                       const std::string& frame_id) {
  sensor_msgs::JointState msg;
  msg.header.frame_id = frame_id;
  msg.name = names;
  msg.position.assign(names.size(), 0.0);
  msg.velocity.assign(names.size(), 0.0);
  msg.effort.assign(names.size(), 0.0);
  return msg;
}

}  // namespace

DvrkSimNode::DvrkSimNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(nh), private_nh_(private_nh) {}

bool DvrkSimNode::configure() {
  rate_hz_ = readParam<double>(private_nh_, "rate_hz", 1000.0);
  if (!(rate_hz_ > 0.0 && rate_hz_ <= 10000.0)) {
    ROS_FATAL("~rate_hz must be in (0, 10000], got %g", rate_hz_);
    return false;
  }
  seed_ = static_cast<uint64_t>(readParam<int>(private_nh_, "seed", static_cast<int>(kDefaultSeed)));
  if (!readOperatorProfile(private_nh_, "dvrk_sim", &operator_profile_)) return false;
  const std::string cp_type = readParam<std::string>(private_nh_, "cp_message_type", "PoseStamped");
  if (cp_type != "PoseStamped" && cp_type != "TransformStamped") {
    ROS_FATAL("~cp_message_type must be PoseStamped or TransformStamped, got '%s'", cp_type.c_str());
    return false;
  }
  publish_transform_ = cp_type == "TransformStamped";
  setpoint_lead_ns_ = msToNs(readParam<double>(private_nh_, "setpoint_lead_ms", 5.0));
  contact_fill_stamp_ = readParam<bool>(private_nh_, "contact_fill_stamp", false);
  rate_log_period_s_ = readParam<double>(private_nh_, "rate_log_period_s", 5.0);
  const double tissue_depth_m = readParam<double>(private_nh_, "tissue_depth_m", 0.104);
  const std::string hand_eye_dir = resolveUrl(
      readParam<std::string>(private_nh_, "hand_eye_dir", "package://surgsync/config/hand_eye"));

  if (!configureFaults()) return false;
  const std::optional<std::vector<Arm>> arm_list =
      parseArmList(readParam<std::string>(private_nh_, "arms", "PSM1 PSM2 ECM"), "arms");
  if (!arm_list) return false;
  if (arm_list->empty()) {
    ROS_FATAL("~arms is empty: name at least one of PSM1, PSM2, PSM3, ECM");
    return false;
  }

  std::vector<std::string> log_topics;
  arms_.reserve(arm_list->size());
  for (Arm arm : *arm_list) {
    const ArmSpec& spec = armSpec(arm);
    SimulatedArm simulated{
        &spec, ArmTrajectory(arm, seed_, operator_profile_), {}, {}, {}, {}, std::nullopt, {}, 0, 0};
    const std::string frame_id = std::string(spec.name) + "_base";
    advertiseArm(simulated, &log_topics);
    simulated.joint_msg = makeJointState(jointNames(arm), frame_id);
    simulated.jaw_msg = makeJointState({"jaw"}, frame_id);
    if (spec.is_psm) {
      const std::string path = handEyeOpenCvPath(hand_eye_dir, spec.name);
      try {
        simulated.contact.emplace(loadHandEye(path), tissue_depth_m);
      } catch (const CalibrationError& err) {
        ROS_FATAL("%s (set ~hand_eye_dir)", err.what());
        return false;
      }
    }
    arms_.push_back(std::move(simulated));
  }

  const std::string log_path = readParam<std::string>(private_nh_, "publish_log", "");
  if (!log_path.empty()) {
    try {
      publish_log_ = std::make_unique<PublishLogWriter>(log_path, log_topics);
    } catch (const std::runtime_error& err) {
      ROS_FATAL("~publish_log: %s", err.what());
      return false;
    }
  }
  ROS_INFO("dvrk_sim: %zu arms, %zu topics at %.1f Hz, seed %llu, cp as %s", arms_.size(),
           log_topics.size(), rate_hz_, static_cast<unsigned long long>(seed_), cp_type.c_str());
  return true;
}

bool DvrkSimNode::configureFaults() {
  faults_.jitter_ns = msToNs(readParam<double>(private_nh_, "jitter_ms", 0.0));
  faults_.burst_period_ns = secToNs(readParam<double>(private_nh_, "burst_period_s", 0.0));
  faults_.burst_samples = readParam<int>(private_nh_, "burst_samples", 20);
  faults_.pause_start_ns = secToNs(readParam<double>(private_nh_, "pause_start_s", 0.0));
  faults_.pause_duration_ns = secToNs(readParam<double>(private_nh_, "pause_duration_s", 0.0));
  faults_.zero_stamp_period_ns =
      secToNs(readParam<double>(private_nh_, "zero_stamp_period_s", 0.0));
  if (faults_.jitter_ns < 0 || faults_.burst_period_ns < 0 || faults_.burst_samples < 0 ||
      faults_.pause_duration_ns < 0 || faults_.zero_stamp_period_ns < 0) {
    ROS_FATAL("fault parameters (jitter_ms, burst_*, pause_*, zero_stamp_period_s) must be >= 0");
    return false;
  }
  if (!parseOptionalArm(readParam<std::string>(private_nh_, "pause_arm", ""), "pause_arm",
                        &faults_.pause_arm) ||
      !parseOptionalArm(readParam<std::string>(private_nh_, "zero_stamp_arm", ""),
                        "zero_stamp_arm", &faults_.zero_stamp_arm)) {
    return false;
  }
  return true;
}

void DvrkSimNode::advertiseArm(SimulatedArm& arm, std::vector<std::string>* log_topics) {
  for (const PlannedTopic& topic : plannedTopics(*arm.spec)) {
    const auto log_id = static_cast<uint32_t>(log_topics->size());
    log_topics->push_back(topic.name);
    if (!topic.row) {  // the contact digital input: an event on change, no backlog to keep
      arm.contact_publisher = nh_.advertise<sensor_msgs::Joy>(topic.name, 10, /*latch=*/false);
      arm.contact_log_id = log_id;
      continue;
    }
    const auto index = static_cast<size_t>(topic.row->id);
    arm.publishers[index] = advertiseKind(topic.kind, topic.name);
    arm.log_ids[index] = log_id;
  }
}

ros::Publisher DvrkSimNode::advertiseKind(dvrk::MessageKind kind, const std::string& name) {
  // 1 s at 1 kHz: a subscriber stalled by a loaded machine (seen: 116 ms) loses nothing.
  constexpr uint32_t kQueue = 1000;
  switch (kind) {
    case dvrk::MessageKind::kJointState: return nh_.advertise<sensor_msgs::JointState>(name, kQueue);
    case dvrk::MessageKind::kTwist: return nh_.advertise<geometry_msgs::TwistStamped>(name, kQueue);
    case dvrk::MessageKind::kPose:
      return publish_transform_ ? nh_.advertise<geometry_msgs::TransformStamped>(name, kQueue)
                                : nh_.advertise<geometry_msgs::PoseStamped>(name, kQueue);
    case dvrk::MessageKind::kContact:
    case dvrk::MessageKind::kImage:
      break;  // not arm kinematics: the table has no such arm row
  }
  return ros::Publisher();
}

void DvrkSimNode::record(uint32_t log_id, int64_t stamp_ns, int64_t sample_ns) {
  if (publish_log_) publish_log_->record(log_id, stamp_ns, sample_ns, nowNs());
}

void DvrkSimNode::publishJointState(SimulatedArm& arm, ArmTopic topic, sensor_msgs::JointState& msg,
                                    int64_t stamp_ns, int64_t sample_ns) {
  msg.header.stamp = rosTimeFromNs(stamp_ns);
  record(arm.log_ids[static_cast<size_t>(topic)], stamp_ns, sample_ns);
  arm.publishers[static_cast<size_t>(topic)].publish(msg);
}

void DvrkSimNode::publishPose(SimulatedArm& arm, ArmTopic topic, const Pose& pose,
                              int64_t stamp_ns, int64_t sample_ns) {
  const ros::Publisher& pub = arm.publishers[static_cast<size_t>(topic)];
  record(arm.log_ids[static_cast<size_t>(topic)], stamp_ns, sample_ns);
  if (publish_transform_) {
    geometry_msgs::TransformStamped msg;
    msg.header.stamp = rosTimeFromNs(stamp_ns);
    msg.header.frame_id = arm.joint_msg.header.frame_id;
    msg.child_frame_id = arm.spec->name;
    msg.transform.translation.x = pose.position_m[0];
    msg.transform.translation.y = pose.position_m[1];
    msg.transform.translation.z = pose.position_m[2];
    msg.transform.rotation.x = pose.orientation_xyzw[0];
    msg.transform.rotation.y = pose.orientation_xyzw[1];
    msg.transform.rotation.z = pose.orientation_xyzw[2];
    msg.transform.rotation.w = pose.orientation_xyzw[3];
    pub.publish(msg);
  } else {
    geometry_msgs::PoseStamped msg;
    msg.header.stamp = rosTimeFromNs(stamp_ns);
    msg.header.frame_id = arm.joint_msg.header.frame_id;
    msg.pose.position.x = pose.position_m[0];
    msg.pose.position.y = pose.position_m[1];
    msg.pose.position.z = pose.position_m[2];
    msg.pose.orientation.x = pose.orientation_xyzw[0];
    msg.pose.orientation.y = pose.orientation_xyzw[1];
    msg.pose.orientation.z = pose.orientation_xyzw[2];
    msg.pose.orientation.w = pose.orientation_xyzw[3];
    pub.publish(msg);
  }
}

void DvrkSimNode::publishContact(SimulatedArm& arm, bool touching, int64_t sample_ns) {
  sensor_msgs::Joy msg;
  // The real dVRK leaves the event's stamp unfilled; consumers stamp on arrival.
  const int64_t stamp_ns = contact_fill_stamp_ ? sample_ns : 0;
  msg.header.stamp = rosTimeFromNs(stamp_ns);
  msg.buttons.push_back(touching ? 1 : 0);
  record(arm.contact_log_id, stamp_ns, sample_ns);
  arm.contact_publisher.publish(msg);
}

void DvrkSimNode::publishSample(SimulatedArm& arm, int64_t k, int64_t sample_ns) {
  const ArmState measured = arm.trajectory.at(sample_ns);
  if (arm.contact) {
    // The digital input is wired separately from the arm's stream: it never pauses.
    const std::optional<bool> change = arm.contact->update(measured.pose.position_m);
    if (change) publishContact(arm, *change, sample_ns);
  }
  if (schedule_->isPaused(arm.spec->arm, k)) return;
  const ArmState setpoint = arm.trajectory.at(sample_ns + setpoint_lead_ns_);
  const int64_t stamp_ns = schedule_->hasZeroStamp(arm.spec->arm, k) ? 0 : sample_ns;

  fillJoints(measured, arm.joint_msg);
  publishJointState(arm, ArmTopic::kMeasuredJs, arm.joint_msg, stamp_ns, sample_ns);
  fillJoints(setpoint, arm.joint_msg);
  publishJointState(arm, ArmTopic::kSetpointJs, arm.joint_msg, stamp_ns, sample_ns);
  publishPose(arm, ArmTopic::kMeasuredCp, measured.pose, stamp_ns, sample_ns);
  publishPose(arm, ArmTopic::kSetpointCp, setpoint.pose, stamp_ns, sample_ns);
  // No base frame is configured (no SUJ, no registration): measured_cp equals local/measured_cp.
  publishPose(arm, ArmTopic::kLocalMeasuredCp, measured.pose, stamp_ns, sample_ns);

  geometry_msgs::TwistStamped twist;
  twist.header.stamp = rosTimeFromNs(stamp_ns);
  twist.header.frame_id = arm.joint_msg.header.frame_id;
  twist.twist.linear.x = measured.twist.linear_mps[0];
  twist.twist.linear.y = measured.twist.linear_mps[1];
  twist.twist.linear.z = measured.twist.linear_mps[2];
  twist.twist.angular.x = measured.twist.angular_radps[0];
  twist.twist.angular.y = measured.twist.angular_radps[1];
  twist.twist.angular.z = measured.twist.angular_radps[2];
  record(arm.log_ids[static_cast<size_t>(ArmTopic::kMeasuredCv)], stamp_ns, sample_ns);
  arm.publishers[static_cast<size_t>(ArmTopic::kMeasuredCv)].publish(twist);

  if (arm.spec->is_psm) {
    fillJaw(measured, arm.jaw_msg);
    publishJointState(arm, ArmTopic::kJawMeasuredJs, arm.jaw_msg, stamp_ns, sample_ns);
    fillJaw(setpoint, arm.jaw_msg);
    publishJointState(arm, ArmTopic::kJawSetpointJs, arm.jaw_msg, stamp_ns, sample_ns);
  }
  ++arm.published_samples;
}

void DvrkSimNode::logRate(int64_t now_ns, int64_t k) {
  const double elapsed_s = nsToSec(now_ns - last_log_ns_);
  if (elapsed_s < rate_log_period_s_) return;
  ROS_INFO("dvrk_sim: %.1f samples/s per arm (target %.1f), worst lag %.1f ms",
           (k - last_log_k_) / elapsed_s, rate_hz_, max_lag_ns_ * 1e-6);
  last_log_ns_ = now_ns;
  last_log_k_ = k;
  if (publish_log_) publish_log_->flush();
  max_lag_ns_ = 0;
}

void DvrkSimNode::run() {
  const int64_t period_ns = secToNs(1.0 / rate_hz_);
  // Start on a whole period of the system clock so that stamps are round numbers.
  const int64_t start_ns = (nowNs() / period_ns + 1) * period_ns;
  schedule_.emplace(start_ns, period_ns, faults_, seed_);
  last_log_ns_ = start_ns;
  int64_t k = 0;
  while (ros::ok()) {
    const int64_t deliver_ns = schedule_->deliveryTimeNs(k);
    int64_t now_ns = nowNs();
    if (now_ns < deliver_ns) {
      sleepUntilNs(deliver_ns);
      now_ns = deliver_ns;
    } else {
      // Behind schedule: publish the overdue sample at once, with its scheduled stamp.
      max_lag_ns_ = std::max(max_lag_ns_, now_ns - deliver_ns);
    }
    const int64_t sample_ns = schedule_->sampleTimeNs(k);
    for (SimulatedArm& arm : arms_) publishSample(arm, k, sample_ns);
    ++k;
    logRate(now_ns, k);
  }
  if (publish_log_) publish_log_->flush();
}

}  // namespace sim
}  // namespace surgsync
