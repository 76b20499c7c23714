#include "surgsync/offline/video_encoder.h"

#include "surgsync/offline/posix_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace surgsync {
namespace offline {

const std::vector<VideoCodecInfo>& videoCodecTable() {
  static const std::vector<VideoCodecInfo> table = {
      {"mjpeg", ".mjpeg", false,
       "concatenated JPEGs (libjpeg-turbo via imencode); no index, every finished frame survives kill -9"},
      {"ffv1", ".mkv", true, "FFV1 in Matroska via OpenCV/FFMPEG; bit-exact, too slow for 1080p60 on 2 cores"},
  };
  return table;
}

std::optional<VideoCodecInfo> findVideoCodec(const std::string& name) {
  for (const VideoCodecInfo& codec : videoCodecTable()) {
    if (codec.name == name) return codec;
  }
  return std::nullopt;
}

std::string videoCodecNames() {
  std::string names;
  for (const VideoCodecInfo& codec : videoCodecTable()) {
    if (!names.empty()) names += ", ";
    names += codec.name;
  }
  return names;
}

EncodedFrameLocation VideoEncoder::writeJpeg(const uint8_t* data, size_t size) {
  const cv::Mat encoded(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data));
  const cv::Mat bgr = cv::imdecode(encoded, cv::IMREAD_COLOR);
  if (bgr.empty()) throw FrameDecodeError("a received JPEG frame does not decode");
  return write(bgr);
}

namespace {

// JPEG per frame, appended to one file with write(2): nothing is buffered in user space, so a frame
// whose write returned is readable after kill -9.
class MjpegFileEncoder : public VideoEncoder {
 public:
  explicit MjpegFileEncoder(int quality) : params_{cv::IMWRITE_JPEG_QUALITY, quality} {}
  ~MjpegFileEncoder() override { close(); }

  void open(const std::string& path, int, int, double) override {
    path_ = path;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
  }

  EncodedFrameLocation write(const cv::Mat& bgr) override {
    if (!cv::imencode(".jpg", bgr, jpeg_, params_)) throw std::runtime_error("JPEG encoding failed");
    return writeJpeg(jpeg_.data(), jpeg_.size());
  }

  // A camera's own JPEG is stored byte for byte: the file stays a concatenation of JPEGs.
  EncodedFrameLocation writeJpeg(const uint8_t* data, size_t size) override {
    EncodedFrameLocation location{static_cast<int64_t>(bytes_), static_cast<int64_t>(size)};
    writeAllOrThrow(fd_, data, size, path_);
    bytes_ += size;
    return location;
  }

  void close() override {
    if (fd_ < 0) return;
    ::fsync(fd_);
    ::close(fd_);
    fd_ = -1;
  }

  uint64_t bytesWritten() const override { return bytes_; }

 private:
  std::vector<int> params_;
  std::vector<unsigned char> jpeg_;
  std::string path_;
  int fd_ = -1;
  uint64_t bytes_ = 0;
};

// A codec that OpenCV's FFMPEG backend writes (FFV1 in Matroska for the lossless option).
class FfmpegVideoEncoder : public VideoEncoder {
 public:
  explicit FfmpegVideoEncoder(int fourcc) : fourcc_(fourcc) {}
  ~FfmpegVideoEncoder() override { close(); }

  void open(const std::string& path, int width, int height, double fps) override {
    path_ = path;
    if (!writer_.open(path, cv::CAP_FFMPEG, fourcc_, fps, cv::Size(width, height), true)) {
      throw std::runtime_error("OpenCV/FFMPEG cannot open " + path + " for writing");
    }
  }

  EncodedFrameLocation write(const cv::Mat& bgr) override {
    writer_.write(bgr);
    return {};
  }

  void close() override {
    if (writer_.isOpened()) writer_.release();
  }

  uint64_t bytesWritten() const override {
    struct stat info;
    return ::stat(path_.c_str(), &info) == 0 ? static_cast<uint64_t>(info.st_size) : 0;
  }

 private:
  int fourcc_;
  std::string path_;
  cv::VideoWriter writer_;
};

}  // namespace

std::unique_ptr<VideoEncoder> makeVideoEncoder(const VideoEncoderOptions& options) {
  if (!findVideoCodec(options.codec)) {
    throw std::invalid_argument("unknown codec '" + options.codec + "' (valid: " + videoCodecNames() + ")");
  }
  if (options.codec == "mjpeg") {
    if (options.jpeg_quality < 1 || options.jpeg_quality > 100) {
      throw std::invalid_argument("jpeg_quality must be in 1..100, got " + std::to_string(options.jpeg_quality));
    }
    return std::make_unique<MjpegFileEncoder>(options.jpeg_quality);
  }
  return std::make_unique<FfmpegVideoEncoder>(cv::VideoWriter::fourcc('F', 'F', 'V', '1'));
}

}  // namespace offline
}  // namespace surgsync
