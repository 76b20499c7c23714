// WireImage: the pre-serialized frame deserializes to the sensor_msgs/Image it stands for.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace sim
}  // namespace surgsync
