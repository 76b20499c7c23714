// WireImage / WireCompressedImage: the pre-serialized frame deserializes to the message it stands
// for.
#include <gtest/gtest.h>

#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include "surgsync/sim/wire_image.h"

namespace surgsync {
namespace sim {
namespace {

TEST(SimWireImage, DeserializesAsTheImageItStandsFor) {
  WireImage wire = makeWireImage("left_camera", 64, 48);
  for (int i = 0; i < 64 * 48 * 3; ++i) wire.pixels()[i] = static_cast<uint8_t>(i * 7);
  ros::Time stamp;
  stamp.fromNSec(1'796'000'000'123'456'789ULL);
  wire.setHeader(42, stamp);
  const ros::SerializedMessage serialized = ros::serialization::serializeMessage(wire);
  EXPECT_EQ(serialized.buf.get(), wire.buffer.get());  // no copy
  sensor_msgs::Image image;
  ros::serialization::deserializeMessage(serialized, image);
  EXPECT_EQ(image.header.seq, 42u);
  EXPECT_EQ(image.header.stamp, stamp);
  EXPECT_EQ(image.header.frame_id, "left_camera");
  EXPECT_EQ(image.width, 64u);
  EXPECT_EQ(image.height, 48u);
  EXPECT_EQ(image.encoding, "bgr8");
  EXPECT_EQ(image.step, 64u * 3);
  ASSERT_EQ(image.data.size(), 64u * 48 * 3);
  for (int i = 0; i < 64 * 48 * 3; i += 97) EXPECT_EQ(image.data[i], static_cast<uint8_t>(i * 7));
  EXPECT_EQ(std::string(ros::message_traits::md5sum<WireImage>()),
            ros::message_traits::md5sum<sensor_msgs::Image>());
}

TEST(SimWireImage, PoolReusesOnlyBuffersNobodyHolds) {
  WireImagePool pool("side_camera", 32, 16);
  WireImage& first = pool.acquire();
  const uint8_t* first_pixels = first.pixels();
  boost::shared_array<uint8_t> held = first.buffer;  // as roscpp's send queue would
  WireImage& second = pool.acquire();
  EXPECT_NE(second.pixels(), first_pixels);
  EXPECT_EQ(pool.size(), 2u);
  held.reset();
  EXPECT_EQ(pool.acquire().pixels(), first_pixels);
  EXPECT_EQ(pool.size(), 2u);
}

TEST(SimWireCompressedImage, RepublishedWithANewHeaderAndCopiedWhileHeld) {
  const std::vector<uint8_t> jpeg = {0xFF, 0xD8, 1, 2, 3, 0xFF, 0xD9};
  WireCompressedImage wire = makeWireCompressedImage("side_camera", "bgr8; jpeg compressed bgr8", jpeg);
  ros::Time stamp;
  stamp.fromNSec(1'796'000'000'987'654'321ULL);
  wire.setHeader(7, stamp);
  const ros::SerializedMessage serialized = ros::serialization::serializeMessage(wire);
  EXPECT_EQ(serialized.buf.get(), wire.buffer.get());  // no copy
  sensor_msgs::CompressedImage image;
  ros::serialization::deserializeMessage(serialized, image);
  EXPECT_EQ(image.header.seq, 7u);
  EXPECT_EQ(image.header.stamp, stamp);
  EXPECT_EQ(image.header.frame_id, "side_camera");
  EXPECT_EQ(image.format, "bgr8; jpeg compressed bgr8");
  EXPECT_EQ(image.data, jpeg);
  EXPECT_EQ(std::string(ros::message_traits::md5sum<WireCompressedImage>()),
            ros::message_traits::md5sum<sensor_msgs::CompressedImage>());
  // Still held (a send queue): the copy gets the next header, the held bytes keep theirs.
  EXPECT_TRUE(wire.inUse());
  WireCompressedImage next = wire.copy();
  EXPECT_FALSE(next.inUse());
  next.setHeader(8, stamp + ros::Duration(0.1));
  sensor_msgs::CompressedImage held;
  ros::serialization::deserializeMessage(serialized, held);
  EXPECT_EQ(held.header.seq, 7u);
  sensor_msgs::CompressedImage copied;
  ros::serialization::deserializeMessage(ros::serialization::serializeMessage(next), copied);
  EXPECT_EQ(copied.header.seq, 8u);
  EXPECT_EQ(copied.data, jpeg);
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
