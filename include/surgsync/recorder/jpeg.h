// JPEG helpers for compressed camera frames (sensor_msgs/CompressedImage, format jpeg): the image
// size read from the JPEG header without decoding, the end of the image data, and the one decode
// to BGR the recorders use. No ROS: the raw logger's pure library uses them too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace recorder {

// Width and height from the first start-of-frame (SOF0..SOF15) segment of a JPEG, walking the
// marker segments from SOI (cost: a few header bytes, no decoding). Returns false with a reason
// when the data is not a JPEG (no SOI), is cut short, or reaches the scan before any SOF.
bool readJpegSize(const uint8_t* data, size_t size, int* width, int* height, std::string* error);

// The number of bytes up to and including the last end-of-image marker (FF D9); 0 when there is
// none. Bytes after it are padding some grabbers append; the raw logger does not store them.
size_t jpegLengthToEndOfImage(const uint8_t* data, size_t size);

// How a compressed frame is decoded. kAccurate: libjpeg's defaults (integer DCT, smooth chroma
// upsampling), the same pixels as cv::imdecode (6.5 ms per 1080p simulator frame on a 2.25 GHz
// EPYC, cv::imdecode 9.1 ms). kFast: the fast integer DCT and chroma replicated: 5.3 ms, but a mean
// error against the camera's image of 0.95 levels instead of 0.06 on the same frame.
enum class JpegDecodeMethod { kAccurate, kFast };

// "accurate" | "fast"; false for any other name.
bool parseJpegDecodeMethod(const std::string& name, JpegDecodeMethod* method);

// The frame as 8-bit BGR: a raw frame's own pixels (shared, no copy), a compressed frame's JPEG
// decoded with libjpeg(-turbo) straight to BGR (a grey JPEG gives three equal channels) into bgr's
// own buffer when it already has that size and owns it alone (a writer thread reuses one Mat: a
// fresh 6 MB allocation per frame costs page faults). Returns false with a reason when the JPEG does
// not decode or decodes to another size than its header says.
bool decodeToBgr(const ImageFrame& frame, cv::Mat* bgr, std::string* error,
                 JpegDecodeMethod method = JpegDecodeMethod::kAccurate);

// A compressed frame's JPEG decoded as decodeToBgr does, in RGB order (what a PNG stores: the PNG
// writer then needs no channel swap). False for a raw frame.
bool decodeToRgb(const ImageFrame& frame, cv::Mat* rgb, std::string* error,
                 JpegDecodeMethod method = JpegDecodeMethod::kAccurate);

}  // namespace recorder
}  // namespace surgsync
