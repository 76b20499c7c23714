#include "surgsync/sim/wire_image.h"

#include <algorithm>

#include <sensor_msgs/image_encodings.h>

namespace surgsync {
namespace sim {

WireImage makeWireImage(const std::string& frame_id, int width_px, int height_px) {
  // Serialize an image with zeroed pixels once; the layout (header, sizes, encoding) is then
  // fixed and only the stamp and the pixels change.
  sensor_msgs::Image image;
  image.header.frame_id = frame_id;
  image.width = static_cast<uint32_t>(width_px);
  image.height = static_cast<uint32_t>(height_px);
  image.encoding = sensor_msgs::image_encodings::BGR8;
  image.step = static_cast<uint32_t>(width_px * 3);
  image.data.resize(static_cast<size_t>(image.step) * height_px);
  const ros::SerializedMessage serialized = ros::serialization::serializeMessage(image);
  WireImage wire;
  wire.buffer = serialized.buf;
  wire.num_bytes = static_cast<uint32_t>(serialized.num_bytes);
  wire.stamp_offset = 4;
  wire.data_offset = wire.num_bytes - static_cast<uint32_t>(image.data.size());
  wire.width_px = width_px;
  wire.height_px = height_px;
  return wire;
}

namespace {

// header.seq, stamp.sec, stamp.nsec as little-endian uint32 (the ROS wire format).
void writeHeaderFields(uint8_t* out, uint32_t seq, const ros::Time& stamp) {
  const uint32_t fields[3] = {seq, stamp.sec, stamp.nsec};
  for (int f = 0; f < 3; ++f) {
    for (int b = 0; b < 4; ++b) out[4 * f + b] = static_cast<uint8_t>(fields[f] >> (8 * b));
  }
}

}  // namespace

void WireImage::setHeader(uint32_t seq, const ros::Time& stamp) {
  writeHeaderFields(buffer.get() + stamp_offset, seq, stamp);
}

WireCompressedImage makeWireCompressedImage(const std::string& frame_id, const std::string& format,
                                            const std::vector<uint8_t>& data) {
  sensor_msgs::CompressedImage image;
  image.header.frame_id = frame_id;
  image.format = format;
  image.data = data;
  const ros::SerializedMessage serialized = ros::serialization::serializeMessage(image);
  WireCompressedImage wire;
  wire.buffer = serialized.buf;
  wire.num_bytes = static_cast<uint32_t>(serialized.num_bytes);
  wire.stamp_offset = 4;
  return wire;
}

void WireCompressedImage::setHeader(uint32_t seq, const ros::Time& stamp) {
  writeHeaderFields(buffer.get() + stamp_offset, seq, stamp);
}

WireCompressedImage WireCompressedImage::copy() const {
  WireCompressedImage out = *this;
  out.buffer = boost::shared_array<uint8_t>(new uint8_t[num_bytes]);
  std::copy(buffer.get(), buffer.get() + num_bytes, out.buffer.get());
  return out;
}

WireImagePool::WireImagePool(const std::string& frame_id, int width_px, int height_px)
    : frame_id_(frame_id), width_px_(width_px), height_px_(height_px) {
  images_.reserve(8);
  images_.push_back(makeWireImage(frame_id_, width_px_, height_px_));
}

WireImage& WireImagePool::acquire() {
  for (WireImage& image : images_) {
    if (image.buffer.use_count() == 1) return image;
  }
  // Never freed while the node runs: the renderer knows buffers by address.
  images_.push_back(makeWireImage(frame_id_, width_px_, height_px_));
  return images_.back();
}

}  // namespace sim
}  // namespace surgsync
