// The stream table drives subscriptions and file names: check what a selection expands to.
#include <gtest/gtest.h>

#include <algorithm>

#include "surgsync/recorder/stream_table.h"

using namespace surgsync::recorder;

namespace {

const StreamSpec* find(const std::vector<StreamSpec>& streams, const std::string& id) {
  for (const auto& s : streams) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

}  // namespace

TEST(StreamTable, LeftCameraIsTheFirstStream) {
  const auto streams = buildStreams(StreamSelection{});
  ASSERT_FALSE(streams.empty());
  EXPECT_EQ(streams[0].id, "left");
  EXPECT_EQ(streams[0].topic, "/endoscope/left/image_raw");
  EXPECT_EQ(streams[0].info_topic, "/endoscope/left/camera_info");
  for (size_t i = 0; i < streams.size(); ++i) EXPECT_EQ(streams[i].index, static_cast<int>(i));
}

TEST(StreamTable, PsmHasJawTopicsAndEcmDoesNot) {
  StreamSelection selection;
  selection.arms = {"PSM1", "ECM"};
  const auto streams = buildStreams(selection);
  // left + right + PSM1 8 topics + ECM 6 topics
  EXPECT_EQ(streams.size(), 2u + 8u + 6u);
  ASSERT_NE(find(streams, "PSM1/jaw/measured_js"), nullptr);
  EXPECT_EQ(find(streams, "PSM1/jaw/measured_js")->topic, "/PSM1/jaw/measured_js");
  EXPECT_EQ(find(streams, "PSM1/jaw/measured_js")->file_stem, "PSM1_jaw_measured_js");
  EXPECT_EQ(find(streams, "ECM/jaw/measured_js"), nullptr);
  EXPECT_EQ(find(streams, "ECM/local/measured_cp")->topic, "/ECM/local/measured_cp");
  EXPECT_EQ(find(streams, "ECM/local/measured_cp")->kind, SampleKind::kPose);
}

TEST(StreamTable, MonoSideAndContactSelection) {
  StreamSelection selection;
  selection.arms = {"PSM2"};
  selection.mono = true;
  selection.side_camera = true;
  selection.side_ns = "rs/";
  selection.camera_ns = "endo";
  selection.contact_arms = {"PSM2"};
  const auto streams = buildStreams(selection);
  EXPECT_EQ(find(streams, "right"), nullptr);
  ASSERT_NE(find(streams, "side"), nullptr);
  EXPECT_EQ(find(streams, "side")->topic, "/rs/image_raw");
  EXPECT_FALSE(find(streams, "side")->required);
  EXPECT_EQ(find(streams, "left")->topic, "/endo/left/image_raw");
  ASSERT_NE(find(streams, "PSM2/contact"), nullptr);
  EXPECT_EQ(find(streams, "PSM2/contact")->topic, "/PSM2/contact");
  EXPECT_EQ(find(streams, "PSM2/contact")->kind, SampleKind::kContact);
  EXPECT_FALSE(find(streams, "PSM2/contact")->required);
}

TEST(StreamTable, CompressedCamerasUseImageTransportsTopic) {
  StreamSelection selection;
  selection.side_camera = true;
  selection.image_transport = ImageTransport::kCompressed;  // grabbers on the endoscope
  selection.side_image_transport = ImageTransport::kRaw;     // a USB side camera
  const auto streams = buildStreams(selection);
  EXPECT_EQ(find(streams, "left")->topic, "/endoscope/left/image_raw/compressed");
  EXPECT_EQ(find(streams, "right")->topic, "/endoscope/right/image_raw/compressed");
  EXPECT_EQ(find(streams, "left")->image_transport, ImageTransport::kCompressed);
  EXPECT_EQ(find(streams, "left")->info_topic, "/endoscope/left/camera_info");  // unchanged
  EXPECT_EQ(find(streams, "side")->topic, "/side/image_raw");
  EXPECT_EQ(find(streams, "side")->image_transport, ImageTransport::kRaw);
  EXPECT_EQ(find(streams, "left")->file_stem, "left");
  ImageTransport transport;
  EXPECT_TRUE(parseImageTransport("compressed", &transport));
  EXPECT_EQ(transport, ImageTransport::kCompressed);
  EXPECT_STREQ(imageTransportName(transport), "compressed");
  EXPECT_TRUE(parseImageTransport("raw", &transport));
  EXPECT_EQ(transport, ImageTransport::kRaw);
  EXPECT_FALSE(parseImageTransport("theora", &transport));
}

TEST(StreamTable, JoinTopicNormalizesSlashes) {
  EXPECT_EQ(joinTopic("/a/", "/b"), "/a/b");
  EXPECT_EQ(joinTopic("a", "b/c"), "/a/b/c");
  EXPECT_EQ(joinTopic("/", "b"), "/b");
}
