// A sensor_msgs/Image kept in its serialized (wire) form, so that camera_sim renders straight
// into the bytes roscpp sends: publishing a 6 MB frame then costs no copy. roscpp holds the buffer
// until every subscriber's socket took it; WireImagePool hands out a buffer nobody holds.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <boost/shared_array.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

namespace surgsync {
namespace sim {

struct WireImage {
  boost::shared_array<uint8_t> buffer;  // uint32 length prefix, then the serialized message
  uint32_t num_bytes = 0;
  uint32_t stamp_offset = 0;  // header.seq, then stamp.sec, stamp.nsec
  uint32_t data_offset = 0;   // first pixel byte
  int width_px = 0;
  int height_px = 0;

  uint8_t* pixels() const { return buffer.get() + data_offset; }
  void setHeader(uint32_t seq, const ros::Time& stamp);
};

WireImage makeWireImage(const std::string& frame_id, int width_px, int height_px);

// A sensor_msgs/CompressedImage in its serialized form: a replayed JPEG is serialized once and
// republished with a new header each time (no copy, no encoding).
struct WireCompressedImage {
  boost::shared_array<uint8_t> buffer;  // uint32 length prefix, then the serialized message
  uint32_t num_bytes = 0;
  uint32_t stamp_offset = 0;  // header.seq, then stamp.sec, stamp.nsec

  void setHeader(uint32_t seq, const ros::Time& stamp);
  // True while roscpp still holds the buffer (a send queue): it must not be rewritten then.
  bool inUse() const { return buffer.use_count() > 1; }
  // The same message in a buffer of its own (for when this one is still in use).
  WireCompressedImage copy() const;
};

WireCompressedImage makeWireCompressedImage(const std::string& frame_id, const std::string& format,
                                            const std::vector<uint8_t>& data);

class WireImagePool {
 public:
  WireImagePool(const std::string& frame_id, int width_px, int height_px);
  // A buffer roscpp no longer references (a new one when all are still queued).
  WireImage& acquire();
  size_t size() const { return images_.size(); }

 private:
  std::string frame_id_;
  int width_px_;
  int height_px_;
  std::vector<WireImage> images_;
};

}  // namespace sim
}  // namespace surgsync

// roscpp hooks: a WireImage is advertised and received as sensor_msgs/Image, and "serializing"
// it hands roscpp the existing buffer.
namespace ros {
namespace message_traits {
template <>
struct MD5Sum<surgsync::sim::WireImage> {
  static const char* value() { return MD5Sum<sensor_msgs::Image>::value(); }
  static const char* value(const surgsync::sim::WireImage&) { return value(); }
};
template <>
struct DataType<surgsync::sim::WireImage> {
  static const char* value() { return DataType<sensor_msgs::Image>::value(); }
  static const char* value(const surgsync::sim::WireImage&) { return value(); }
};
template <>
struct Definition<surgsync::sim::WireImage> {
  static const char* value() { return Definition<sensor_msgs::Image>::value(); }
  static const char* value(const surgsync::sim::WireImage&) { return value(); }
};
template <>
struct HasHeader<surgsync::sim::WireImage> : TrueType {};

template <>
struct MD5Sum<surgsync::sim::WireCompressedImage> {
  static const char* value() { return MD5Sum<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const surgsync::sim::WireCompressedImage&) { return value(); }
};
template <>
struct DataType<surgsync::sim::WireCompressedImage> {
  static const char* value() { return DataType<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const surgsync::sim::WireCompressedImage&) { return value(); }
};
template <>
struct Definition<surgsync::sim::WireCompressedImage> {
  static const char* value() { return Definition<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const surgsync::sim::WireCompressedImage&) { return value(); }
};
template <>
struct HasHeader<surgsync::sim::WireCompressedImage> : TrueType {};
}  // namespace message_traits

namespace serialization {
template <>
inline SerializedMessage serializeMessage<surgsync::sim::WireImage>(
    const surgsync::sim::WireImage& image) {
  SerializedMessage m(image.buffer, image.num_bytes);
  m.message_start = image.buffer.get() + 4;
  return m;
}
template <>
inline SerializedMessage serializeMessage<surgsync::sim::WireCompressedImage>(
    const surgsync::sim::WireCompressedImage& image) {
  SerializedMessage m(image.buffer, image.num_bytes);
  m.message_start = image.buffer.get() + 4;
  return m;
}
}  // namespace serialization
}  // namespace ros
