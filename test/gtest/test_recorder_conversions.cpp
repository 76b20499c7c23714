// ROS message -> plain sample conversions (no master: messages are plain structs).
#include <gtest/gtest.h>

#include <boost/make_shared.hpp>

#include "surgsync/recorder/calibration_io.h"
#include "surgsync/recorder/conversions.h"

using namespace surgsync::recorder;

TEST(Conversions, PoseAndTransformGiveTheSamePose) {
  geometry_msgs::PoseStamped pose;
  pose.header.stamp = ros::Time(12, 345);
  pose.pose.position.x = 0.1;
  pose.pose.position.z = -0.2;
  pose.pose.orientation.w = 0.5;
  pose.pose.orientation.x = 0.5;
  geometry_msgs::TransformStamped transform;
  transform.header.stamp = pose.header.stamp;
  transform.transform.translation.x = 0.1;
  transform.transform.translation.z = -0.2;
  transform.transform.rotation.w = 0.5;
  transform.transform.rotation.x = 0.5;
  const KinematicSample a = fromPoseStamped(pose, 7);
  const KinematicSample b = fromTransformStamped(transform, 7);
  EXPECT_EQ(a.stamp_ns, 12000000345);
  EXPECT_EQ(a.receive_ns, 7);
  const auto& pa = std::get<PoseData>(a.data);
  const auto& pb = std::get<PoseData>(b.data);
  EXPECT_EQ(pa.position, pb.position);
  EXPECT_EQ(pa.orientation, pb.orientation);
  EXPECT_EQ(pa.orientation[0], 0.5);  // x first, w last
  EXPECT_EQ(pa.orientation[3], 0.5);
}

TEST(Conversions, JointStateKeepsAllVectors) {
  sensor_msgs::JointState js;
  js.header.stamp = ros::Time(1, 0);
  js.position = {1, 2, 3};
  js.velocity = {4, 5, 6};
  js.effort = {7, 8, 9};
  const auto sample = fromJointState(js, 0);
  const auto& data = std::get<JointStateData>(sample.data);
  EXPECT_EQ(data.position, js.position);
  EXPECT_EQ(data.effort, js.effort);
}

TEST(Conversions, ContactJoyNeedsAButton) {
  sensor_msgs::Joy joy;
  ContactSample sample;
  EXPECT_FALSE(fromContactJoy(joy, 0, &sample));
  joy.buttons = {1};
  joy.header.stamp = ros::Time(3, 0);
  ASSERT_TRUE(fromContactJoy(joy, 0, &sample));
  EXPECT_TRUE(sample.in_contact);
  EXPECT_EQ(sample.stamp_ns, 3000000000);
}

TEST(Conversions, ImageSharesBgrAndRejectsUnknownEncoding) {
  auto msg = boost::make_shared<sensor_msgs::Image>();
  msg->encoding = "bgr8";
  msg->width = 4;
  msg->height = 2;
  msg->step = 12;
  msg->data.assign(24, 9);
  ImageFrame frame;
  std::string error;
  ASSERT_TRUE(fromImage(msg, 0, &frame, &error)) << error;
  EXPECT_EQ(frame.bgr.cols, 4);
  EXPECT_EQ(frame.bgr.type(), CV_8UC3);
  EXPECT_EQ(frame.bgr.data, msg->data.data());  // no copy
  msg->encoding = "16UC1";
  EXPECT_FALSE(fromImage(msg, 0, &frame, &error));
  EXPECT_NE(error.find("16UC1"), std::string::npos);
}

TEST(Calibration, StereoExtrinsicsFromRectifiedPair) {
  CameraCalibration left, right;
  left.R = right.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  left.K = right.K = {800, 0, 320, 0, 800, 240, 0, 0, 1};
  right.P = {800, 0, 320, -4.0, 0, 800, 240, 0, 0, 0, 1, 0};  // baseline 5 mm
  const StereoExtrinsics stereo = stereoFromCameraInfo(left, right);
  EXPECT_DOUBLE_EQ(stereo.T[0], -0.005);
  EXPECT_DOUBLE_EQ(stereo.R[0], 1.0);
  const auto params = stereoCalibParams(left, right);
  EXPECT_DOUBLE_EQ(params["baseline_m"].get<double>(), 0.005);
  const std::string yaml = cameraCalibrationYaml(right, stereo);
  EXPECT_NE(yaml.find("T_stereo:\n  rows: 3\n  cols: 1\n  data: [-0.005, 0, 0]"),
            std::string::npos)
      << yaml;
}
