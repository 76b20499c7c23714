#include "surgsync/recorder/jpeg.h"

#include <opencv2/imgcodecs.hpp>

namespace surgsync {
namespace recorder {

namespace {

constexpr uint8_t kMarker = 0xFF;
constexpr uint8_t kStartOfImage = 0xD8;
constexpr uint8_t kEndOfImage = 0xD9;
constexpr uint8_t kStartOfScan = 0xDA;

// SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC), which share the range.
bool isStartOfFrame(uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// Markers that stand alone, without a length field: TEM and RST0..RST7.
bool isStandalone(uint8_t marker) { return marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7); }

int bigEndian16(const uint8_t* p) { return (p[0] << 8) | p[1]; }

}  // namespace

bool readJpegSize(const uint8_t* data, size_t size, int* width, int* height, std::string* error) {
  if (size < 4 || data[0] != kMarker || data[1] != kStartOfImage) {
    *error = "not a JPEG (the data does not start with the SOI marker FF D8)";
    return false;
  }
  size_t pos = 2;
  while (pos + 4 <= size) {
    if (data[pos] != kMarker) {
      *error = "corrupt JPEG header (no marker at byte " + std::to_string(pos) + ")";
      return false;
    }
    const uint8_t marker = data[pos + 1];
    if (marker == kMarker) {  // fill byte before a marker
      ++pos;
      continue;
    }
    if (isStandalone(marker)) {
      pos += 2;
      continue;
    }
    if (marker == kStartOfScan || marker == kEndOfImage) break;
    const size_t length = static_cast<size_t>(bigEndian16(data + pos + 2));
    if (length < 2) {
      *error = "corrupt JPEG header (segment length " + std::to_string(length) + ")";
      return false;
    }
    if (isStartOfFrame(marker)) {
      // length(2) precision(1) height(2) width(2) components(1)
      if (length < 8 || pos + 2 + 7 > size) break;
      *height = bigEndian16(data + pos + 5);
      *width = bigEndian16(data + pos + 7);
      if (*width <= 0 || *height <= 0) {
        *error = "JPEG header gives an empty image (" + std::to_string(*width) + "x" +
                 std::to_string(*height) + ")";
        return false;
      }
      return true;
    }
    pos += 2 + length;
  }
  *error = "JPEG without a frame header (no SOF segment before the image data; cut short?)";
  return false;
}

size_t jpegLengthToEndOfImage(const uint8_t* data, size_t size) {
  for (size_t end = size; end >= 2; --end) {
    if (data[end - 2] == kMarker && data[end - 1] == kEndOfImage) return end;
  }
  return 0;
}

bool decodeToBgr(const ImageFrame& frame, cv::Mat* bgr, std::string* error) {
  if (!frame.isCompressed()) {
    if (frame.bgr.empty() || frame.bgr.type() != CV_8UC3) {
      *error = "frame has no BGR pixels and no JPEG data";
      return false;
    }
    *bgr = frame.bgr;
    return true;
  }
  // imdecode reads the bytes in place (the Mat header does not copy them).
  const cv::Mat encoded(1, static_cast<int>(frame.jpeg_size), CV_8UC1,
                        const_cast<uint8_t*>(frame.jpeg_data));
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(encoded, cv::IMREAD_COLOR);
  } catch (const cv::Exception& err) {
    *error = std::string("JPEG decoding failed: ") + err.what();
    return false;
  }
  if (decoded.empty()) {
    *error = "JPEG decoding failed (" + std::to_string(frame.jpeg_size) + " bytes)";
    return false;
  }
  if (frame.width > 0 && (decoded.cols != frame.width || decoded.rows != frame.height)) {
    *error = "JPEG decodes to " + std::to_string(decoded.cols) + "x" + std::to_string(decoded.rows) +
             " but its header says " + std::to_string(frame.width) + "x" + std::to_string(frame.height);
    return false;
  }
  *bgr = decoded;
  return true;
}

}  // namespace recorder
}  // namespace surgsync
