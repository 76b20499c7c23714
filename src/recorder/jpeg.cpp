#include "surgsync/recorder/jpeg.h"

#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE

#include <jpeglib.h>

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

bool parseJpegDecodeMethod(const std::string& name, JpegDecodeMethod* method) {
  if (name == "accurate") {
    *method = JpegDecodeMethod::kAccurate;
  } else if (name == "fast") {
    *method = JpegDecodeMethod::kFast;
  } else {
    return false;
  }
  return true;
}

namespace {

// libjpeg reports a fatal error through error_exit, which must not return: jump back to the
// decode call (no C++ object with a destructor lives between setjmp and the jump).
struct JpegErrorManager {
  jpeg_error_mgr base;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jumpOnError(j_common_ptr info) {
  auto* manager = reinterpret_cast<JpegErrorManager*>(info->err);
  (*info->err->format_message)(info, manager->message);
  std::longjmp(manager->jump, 1);
}

void ignoreMessage(j_common_ptr) {}  // warnings (e.g. extraneous bytes) do not stop a decode

// Returns nullptr on success, else libjpeg's message (in manager->message). `out` is created as
// `width`x`height` BGR before the first scanline.
const char* decodeInto(const uint8_t* data, size_t size, JpegDecodeMethod method, bool rgb_order,
                       cv::Mat* out, JpegErrorManager* manager) {
  jpeg_decompress_struct info;
  info.err = jpeg_std_error(&manager->base);
  manager->base.error_exit = jumpOnError;
  manager->base.output_message = ignoreMessage;
  if (setjmp(manager->jump)) {
    jpeg_destroy_decompress(&info);
    return manager->message;
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, data, static_cast<unsigned long>(size));
  jpeg_read_header(&info, TRUE);
  // libjpeg-turbo writes the channel order itself: no conversion pass.
  info.out_color_space = rgb_order ? JCS_EXT_RGB : JCS_EXT_BGR;
  if (method == JpegDecodeMethod::kFast) {
    info.dct_method = JDCT_IFAST;
    info.do_fancy_upsampling = FALSE;
  }
  jpeg_start_decompress(&info);
  out->create(static_cast<int>(info.output_height), static_cast<int>(info.output_width), CV_8UC3);
  while (info.output_scanline < info.output_height) {
    JSAMPROW rows[16];
    const JDIMENSION first = info.output_scanline;
    JDIMENSION count = 0;
    for (; count < 16 && first + count < info.output_height; ++count) rows[count] = out->ptr(first + count);
    jpeg_read_scanlines(&info, rows, count);
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return nullptr;
}

bool decodeCompressed(const ImageFrame& frame, JpegDecodeMethod method, bool rgb_order, cv::Mat* out,
                      std::string* error) {
  // Reuse out's buffer only when it owns it alone (never write into a message's pixels).
  if (out->u == nullptr || out->u->refcount != 1) out->release();
  JpegErrorManager manager;
  if (const char* reason = decodeInto(frame.jpeg_data, frame.jpeg_size, method, rgb_order, out, &manager)) {
    *error = "JPEG decoding failed (" + std::to_string(frame.jpeg_size) + " bytes): " + reason;
    out->release();
    return false;
  }
  if (out->channels() != 3 || out->empty()) {
    *error = "JPEG decoding failed (" + std::to_string(frame.jpeg_size) + " bytes)";
    return false;
  }
  if (frame.width > 0 && (out->cols != frame.width || out->rows != frame.height)) {
    *error = "JPEG decodes to " + std::to_string(out->cols) + "x" + std::to_string(out->rows) +
             " but its header says " + std::to_string(frame.width) + "x" + std::to_string(frame.height);
    return false;
  }
  return true;
}

}  // namespace

bool decodeToBgr(const ImageFrame& frame, cv::Mat* bgr, std::string* error, JpegDecodeMethod method) {
  if (!frame.isCompressed()) {
    if (frame.bgr.empty() || frame.bgr.type() != CV_8UC3) {
      *error = "frame has no BGR pixels and no JPEG data";
      return false;
    }
    *bgr = frame.bgr;
    return true;
  }
  return decodeCompressed(frame, method, false, bgr, error);
}

bool decodeToRgb(const ImageFrame& frame, cv::Mat* rgb, std::string* error, JpegDecodeMethod method) {
  if (!frame.isCompressed()) {
    *error = "decodeToRgb needs a compressed frame";
    return false;
  }
  return decodeCompressed(frame, method, true, rgb, error);
}

}  // namespace recorder
}  // namespace surgsync
