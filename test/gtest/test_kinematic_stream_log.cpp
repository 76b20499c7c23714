// KinematicStreamLog: samples -> records, layout from the first sample, length mismatches.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "surgsync/offline/kinematic_stream_log.h"

using namespace surgsync::offline;
using surgsync::recorder::ContactSample;
using surgsync::recorder::JointStateData;
using surgsync::recorder::KinematicSample;
using surgsync::recorder::PoseData;
using surgsync::recorder::TwistData;

namespace {

KinematicSample jointSample(int64_t stamp_ns, std::vector<double> position, std::vector<double> velocity,
                            std::vector<double> effort) {
  KinematicSample sample;
  sample.stamp_ns = stamp_ns;
  sample.receive_ns = stamp_ns + 5;
  sample.data = JointStateData{{}, std::move(position), std::move(velocity), std::move(effort)};
  return sample;
}

size_t fileSize(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  return static_cast<size_t>(in.tellg());
}

}  // namespace

TEST(KinematicStreamLog, LayoutFollowsTheFirstJointState) {
  // The dVRK may publish an empty effort array: that group is 0 long, not NaN-padded.
  const KinLogLayout layout = layoutOfFirstSample(surgsync::dvrk::MessageKind::kJointState, jointSample(1, {1, 2}, {3, 4}, {}));
  EXPECT_EQ(layout.group_counts, (std::vector<uint32_t>{2, 2, 0}));
  KinematicSample pose;
  pose.data = PoseData{};
  EXPECT_EQ(layoutOfFirstSample(surgsync::dvrk::MessageKind::kPose, pose).group_counts, (std::vector<uint32_t>{3, 4}));
}

TEST(KinematicStreamLog, ShorterMessageIsPaddedWithNanAndReported) {
  const KinLogLayout layout = kinLogLayoutFor(surgsync::dvrk::MessageKind::kJointState, 3);
  std::vector<double> values;
  EXPECT_TRUE(kinematicRecordValues(jointSample(1, {1, 2, 3}, {4, 5, 6}, {7, 8, 9}), layout, &values));
  EXPECT_EQ(values, (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_FALSE(kinematicRecordValues(jointSample(1, {1, 2}, {4, 5, 6}, {7, 8, 9, 10}), layout, &values));
  ASSERT_EQ(values.size(), 9u);
  EXPECT_TRUE(std::isnan(values[2]));
  EXPECT_EQ(values[8], 9.0);  // a longer group is cut to the layout
}

TEST(KinematicStreamLog, TwistAndPoseValuesInGroupOrder) {
  KinematicSample twist;
  twist.data = TwistData{{{1, 2, 3}}, {{4, 5, 6}}};
  std::vector<double> values;
  EXPECT_TRUE(kinematicRecordValues(twist, kinLogLayoutFor(surgsync::dvrk::MessageKind::kTwist, 0), &values));
  EXPECT_EQ(values, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_FALSE(kinematicRecordValues(twist, kinLogLayoutFor(surgsync::dvrk::MessageKind::kPose, 0), &values));
}

TEST(KinematicStreamLog, FileIsCreatedAtTheFirstSampleAndCounts) {
  const std::string path = ::testing::TempDir() + "/stream_log_js.bin";
  std::remove(path.c_str());
  KinematicStreamLog log(path, "/PSM1/jaw/measured_js", surgsync::dvrk::MessageKind::kJointState, 100000000);
  EXPECT_FALSE(std::ifstream(path).good()) << "no file before the first sample";
  EXPECT_TRUE(log.append(jointSample(10, {0.5}, {0.1}, {0.0}), 0));
  EXPECT_FALSE(log.append(jointSample(20, {0.6}, {}, {0.0}), 1));
  log.close();
  const KinematicStreamStats stats = log.stats();
  EXPECT_EQ(stats.samples, 2u);
  EXPECT_EQ(stats.length_mismatches, 1u);
  EXPECT_EQ(stats.first_stamp_ns, 10);
  EXPECT_EQ(stats.last_stamp_ns, 20);
  EXPECT_EQ(fileSize(path), stats.bytes);
}

TEST(KinematicStreamLog, ContactStateIsOneOrZero) {
  const std::string path = ::testing::TempDir() + "/stream_log_contact.bin";
  KinematicStreamLog log(path, "/PSM1/contact", surgsync::dvrk::MessageKind::kContact, 100000000);
  EXPECT_TRUE(log.append(ContactSample{5, 6, true}, 0));
  EXPECT_TRUE(log.append(ContactSample{7, 8, false}, 0));
  log.close();
  EXPECT_EQ(log.stats().samples, 2u);
}

TEST(KinematicStreamLog, AFileThatCannotBeCreatedIsLatchedNotThrown) {
  KinematicStreamLog log("/nonexistent-dir/contact.bin", "/PSM1/contact", surgsync::dvrk::MessageKind::kContact, 100000000);
  ContactSample sample;
  sample.stamp_ns = 10;
  sample.in_contact = true;
  EXPECT_NO_THROW(log.append(sample, 0));
  EXPECT_NO_THROW(log.append(sample, 1));
  EXPECT_NO_THROW(log.flush());
  EXPECT_NO_THROW(log.close());
  const KinematicStreamStats stats = log.stats();
  EXPECT_NE(stats.write_error.find("/nonexistent-dir/contact.bin"), std::string::npos) << stats.write_error;
  EXPECT_EQ(stats.samples_lost, 2u);
  EXPECT_EQ(stats.samples, 0u);
}
