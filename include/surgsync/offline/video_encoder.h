// Per-camera video file encoders for the raw logger. The codec table is the one place that names
// the codecs, their file extensions and whether a crash leaves the file readable frame by frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace surgsync {
namespace offline {

struct VideoCodecInfo {
  std::string name;       // the `codec` parameter value
  std::string extension;  // file extension, with the dot
  bool lossless;
  std::string description;
};

const std::vector<VideoCodecInfo>& videoCodecTable();
// nullopt for an unknown name; callers list videoCodecNames() in their error.
std::optional<VideoCodecInfo> findVideoCodec(const std::string& name);
std::string videoCodecNames();  // "mjpeg, ffv1"

// Where a frame landed in the file, when the container allows random access by byte range.
struct EncodedFrameLocation {
  int64_t byte_offset = -1;
  int64_t byte_size = -1;
};

// A received JPEG that does not decode (writeJpeg of an encoder that needs pixels): that frame is
// lost, the encoder is still usable.
class FrameDecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class VideoEncoder {
 public:
  virtual ~VideoEncoder() = default;
  // Opens the file on the first frame (its size fixes the video's size). Throws on I/O errors.
  virtual void open(const std::string& path, int width, int height, double fps) = 0;
  virtual EncodedFrameLocation write(const cv::Mat& bgr) = 0;
  // A frame that arrived as JPEG (a compressed camera). This default decodes it and calls write()
  // (throws FrameDecodeError when it does not decode); the mjpeg encoder appends the bytes as
  // they are, neither decoded nor re-encoded.
  virtual EncodedFrameLocation writeJpeg(const uint8_t* data, size_t size);
  virtual void close() = 0;
  virtual uint64_t bytesWritten() const = 0;
};

struct VideoEncoderOptions {
  std::string codec = "mjpeg";
  int jpeg_quality = 90;  // mjpeg only, 1..100
};

// Throws std::invalid_argument for an unknown codec or a quality outside 1..100.
std::unique_ptr<VideoEncoder> makeVideoEncoder(const VideoEncoderOptions& options);

}  // namespace offline
}  // namespace surgsync
