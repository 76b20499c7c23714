// Compressed camera frames: the JPEG header size parse, the compressed ImageFrame from a
// sensor_msgs/CompressedImage (no copy, clear rejections) and its one decode to BGR.
#include <gtest/gtest.h>

#include <boost/make_shared.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "surgsync/recorder/conversions.h"
#include "surgsync/recorder/jpeg.h"

using namespace surgsync::recorder;

namespace {

cv::Mat testPattern(int width, int height) {
  cv::Mat bgr(height, width, CV_8UC3, cv::Scalar(40, 120, 200));
  cv::rectangle(bgr, cv::Rect(width / 4, height / 4, width / 2, height / 2), cv::Scalar(250, 10, 90),
                cv::FILLED);
  return bgr;
}

std::vector<uint8_t> jpegOf(const cv::Mat& bgr, bool progressive = false) {
  std::vector<uint8_t> out;
  cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, 90, cv::IMWRITE_JPEG_PROGRESSIVE, progressive ? 1 : 0});
  return out;
}

sensor_msgs::CompressedImagePtr compressedMessage(const std::vector<uint8_t>& data, const std::string& format) {
  auto msg = boost::make_shared<sensor_msgs::CompressedImage>();
  msg->header.stamp = ros::Time(12, 345);
  msg->header.frame_id = "left_camera";
  msg->format = format;
  msg->data = data;
  return msg;
}

}  // namespace

TEST(JpegSize, ReadsWidthAndHeightFromTheHeaderWithoutDecoding) {
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(1921, 1081), cv::Size(1, 1), cv::Size(640, 7)}) {
    for (bool progressive : {false, true}) {  // SOF0 and SOF2
      const std::vector<uint8_t> jpeg = jpegOf(testPattern(size.width, size.height), progressive);
      int width = 0, height = 0;
      std::string error;
      ASSERT_TRUE(readJpegSize(jpeg.data(), jpeg.size(), &width, &height, &error)) << error;
      EXPECT_EQ(width, size.width);
      EXPECT_EQ(height, size.height);
    }
  }
}

TEST(JpegSize, RejectsOtherDataAndCutHeaders) {
  int width = 0, height = 0;
  std::string error;
  std::vector<uint8_t> png;
  cv::imencode(".png", testPattern(8, 8), png);
  EXPECT_FALSE(readJpegSize(png.data(), png.size(), &width, &height, &error));
  EXPECT_NE(error.find("SOI"), std::string::npos) << error;
  const std::vector<uint8_t> jpeg = jpegOf(testPattern(64, 48));
  EXPECT_FALSE(readJpegSize(jpeg.data(), 22, &width, &height, &error));  // cut after APP0
  EXPECT_NE(error.find("no SOF"), std::string::npos) << error;
  std::vector<uint8_t> corrupt = jpeg;
  corrupt[2] = 0x12;  // no marker where the first segment should start
  EXPECT_FALSE(readJpegSize(corrupt.data(), corrupt.size(), &width, &height, &error));
  EXPECT_NE(error.find("corrupt"), std::string::npos) << error;
}

TEST(JpegSize, EndOfImageLeavesPaddingOut) {
  std::vector<uint8_t> jpeg = jpegOf(testPattern(32, 16));
  const size_t length = jpeg.size();
  EXPECT_EQ(jpegLengthToEndOfImage(jpeg.data(), jpeg.size()), length);
  jpeg.insert(jpeg.end(), 7, 0x00);  // a grabber's zero padding
  EXPECT_EQ(jpegLengthToEndOfImage(jpeg.data(), jpeg.size()), length);
  EXPECT_EQ(jpegLengthToEndOfImage(jpeg.data(), length - 1), 0u);  // cut: no end marker
}

TEST(CompressedFrame, PointsAtTheMessageBytesAndDecodesOnlyOnRequest) {
  const cv::Mat original = testPattern(320, 240);
  const std::vector<uint8_t> jpeg = jpegOf(original);
  for (const std::string format : {"jpeg", "bgr8; jpeg compressed bgr8", "rgb8; jpeg compressed bgr8", ""}) {
    const auto msg = compressedMessage(jpeg, format);
    ImageFrame frame;
    std::string error;
    ASSERT_TRUE(fromCompressedImage(msg, 99, &frame, &error)) << format << ": " << error;
    EXPECT_TRUE(frame.isCompressed());
    EXPECT_TRUE(frame.bgr.empty());                // not decoded on the callback thread
    EXPECT_EQ(frame.jpeg_data, msg->data.data());  // no copy
    EXPECT_EQ(frame.jpeg_size, jpeg.size());
    EXPECT_EQ(frame.size(), cv::Size(320, 240));   // from the header
    EXPECT_EQ(frame.stamp_ns, 12'000'000'345LL);
    EXPECT_EQ(frame.receive_ns, 99);
    EXPECT_EQ(frame.frame_id, "left_camera");
    cv::Mat bgr;
    ASSERT_TRUE(decodeToBgr(frame, &bgr, &error)) << error;
    const cv::Mat reference = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    ASSERT_EQ(bgr.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(bgr, reference, cv::NORM_INF), 0.0);  // the same pixels as a plain decode
    // ... and close to what was encoded (lossy: a mean error, edges lose most to chroma subsampling)
    EXPECT_LT(cv::norm(bgr, original, cv::NORM_L1) / (bgr.total() * 3), 4.0);
  }
}

TEST(CompressedFrame, KeepsTheMessageAliveAndLeavesPaddingOut) {
  std::vector<uint8_t> jpeg = jpegOf(testPattern(64, 48));
  const size_t length = jpeg.size();
  jpeg.insert(jpeg.end(), 5, 0x00);
  ImageFrame frame;
  std::string error;
  {
    const auto msg = compressedMessage(jpeg, "jpeg");
    ASSERT_TRUE(fromCompressedImage(msg, 0, &frame, &error)) << error;
  }  // the caller's pointer is gone; the frame's owner still holds the message
  EXPECT_EQ(frame.jpeg_size, length);
  EXPECT_EQ(std::vector<uint8_t>(frame.jpeg_data, frame.jpeg_data + frame.jpeg_size),
            std::vector<uint8_t>(jpeg.begin(), jpeg.begin() + length));
  cv::Mat bgr;
  EXPECT_TRUE(decodeToBgr(frame, &bgr, &error)) << error;
}

TEST(CompressedFrame, PngAndOtherFormatsAreRejectedWithTheFix) {
  std::vector<uint8_t> png;
  cv::imencode(".png", testPattern(16, 16), png);
  ImageFrame frame;
  std::string error;
  EXPECT_FALSE(fromCompressedImage(compressedMessage(png, "png"), 0, &frame, &error));
  EXPECT_NE(error.find("PNG"), std::string::npos) << error;
  EXPECT_NE(error.find("jpeg"), std::string::npos) << error;
  EXPECT_FALSE(fromCompressedImage(compressedMessage(png, "bgr8; png compressed bgr8"), 0, &frame, &error));
  EXPECT_NE(error.find("PNG"), std::string::npos) << error;
  EXPECT_FALSE(fromCompressedImage(compressedMessage(png, "theora"), 0, &frame, &error));
  EXPECT_NE(error.find("'theora'"), std::string::npos) << error;
  EXPECT_FALSE(fromCompressedImage(compressedMessage(png, "jpeg"), 0, &frame, &error));  // PNG bytes
  EXPECT_NE(error.find("not a JPEG"), std::string::npos) << error;
  std::vector<uint8_t> cut = jpegOf(testPattern(64, 48));
  cut.resize(cut.size() - 20);
  EXPECT_FALSE(fromCompressedImage(compressedMessage(cut, "jpeg"), 0, &frame, &error));
  EXPECT_NE(error.find("end-of-image"), std::string::npos) << error;
}

TEST(CompressedFrame, UndecodableJpegIsAnErrorNotACrash) {
  std::vector<uint8_t> jpeg = jpegOf(testPattern(64, 48));
  const auto msg = compressedMessage(jpeg, "jpeg");
  ImageFrame frame;
  std::string error;
  ASSERT_TRUE(fromCompressedImage(msg, 0, &frame, &error)) << error;
  frame.width = 65;  // the header said otherwise: a decode must not pass it off as this frame
  cv::Mat bgr;
  EXPECT_FALSE(decodeToBgr(frame, &bgr, &error));
  EXPECT_NE(error.find("header says 65x48"), std::string::npos) << error;
}

TEST(RawFrame, DecodeToBgrSharesThePixels) {
  ImageFrame frame;
  frame.bgr = testPattern(8, 4);
  cv::Mat bgr;
  std::string error;
  ASSERT_TRUE(decodeToBgr(frame, &bgr, &error)) << error;
  EXPECT_EQ(bgr.data, frame.bgr.data);
  EXPECT_FALSE(frame.isCompressed());
  EXPECT_EQ(frame.size(), cv::Size(8, 4));
}

TEST(CompressedFrame, FastDecodeIsCloseToTheAccurateOne) {
  cv::Mat original(240, 320, CV_8UC3);
  cv::randu(original, 0, 255);
  cv::GaussianBlur(original, original, cv::Size(9, 9), 3.0);  // camera-like: mostly smooth
  const auto msg = compressedMessage(jpegOf(original), "jpeg");
  ImageFrame frame;
  std::string error;
  ASSERT_TRUE(fromCompressedImage(msg, 0, &frame, &error)) << error;
  cv::Mat accurate, fast;
  ASSERT_TRUE(decodeToBgr(frame, &accurate, &error, JpegDecodeMethod::kAccurate)) << error;
  ASSERT_TRUE(decodeToBgr(frame, &fast, &error, JpegDecodeMethod::kFast)) << error;
  ASSERT_EQ(fast.size(), accurate.size());
  EXPECT_GT(cv::norm(fast, accurate, cv::NORM_INF), 0.0);  // really the other method
  EXPECT_LT(cv::norm(fast, accurate, cv::NORM_L1) / (fast.total() * 3), 3.0);
}

TEST(CompressedFrame, ProgressiveAndGreyJpegsDecode) {
  const cv::Mat original = testPattern(96, 64);
  for (const auto method : {JpegDecodeMethod::kAccurate, JpegDecodeMethod::kFast}) {
    ImageFrame frame;
    std::string error;
    ASSERT_TRUE(fromCompressedImage(compressedMessage(jpegOf(original, true), "jpeg"), 0, &frame, &error));
    cv::Mat bgr;
    ASSERT_TRUE(decodeToBgr(frame, &bgr, &error, method)) << error;
    EXPECT_LT(cv::norm(bgr, original, cv::NORM_L1) / (bgr.total() * 3), 6.0);
    cv::Mat grey;
    cv::cvtColor(original, grey, cv::COLOR_BGR2GRAY);
    ASSERT_TRUE(fromCompressedImage(compressedMessage(jpegOf(grey), "jpeg"), 0, &frame, &error));
    ASSERT_TRUE(decodeToBgr(frame, &bgr, &error, method)) << error;
    ASSERT_EQ(bgr.type(), CV_8UC3);
    std::vector<cv::Mat> channels;
    cv::split(bgr, channels);
    EXPECT_EQ(cv::norm(channels[0], channels[2], cv::NORM_INF), 0.0);
  }
}

TEST(CompressedFrame, CorruptJpegIsAnErrorNotACrash) {
  std::vector<uint8_t> jpeg = jpegOf(testPattern(64, 48));
  ImageFrame frame;
  std::string error;
  ASSERT_TRUE(fromCompressedImage(compressedMessage(jpeg, "jpeg"), 0, &frame, &error)) << error;
  // Huffman tables and quantization tables gone: the header parses, the decoder cannot go on.
  std::vector<uint8_t> broken(jpeg.begin(), jpeg.begin() + 2);
  broken.insert(broken.end(), jpeg.end() - 40, jpeg.end());
  frame.jpeg_data = broken.data();
  frame.jpeg_size = broken.size();
  frame.width = 0;
  cv::Mat bgr;
  EXPECT_FALSE(decodeToBgr(frame, &bgr, &error));
  EXPECT_NE(error.find("JPEG decoding failed"), std::string::npos) << error;
}

TEST(CompressedFrame, ReusesItsOwnBufferButNeverAnotherFramesPixels) {
  const auto msg = compressedMessage(jpegOf(testPattern(64, 48)), "jpeg");
  ImageFrame compressed;
  std::string error;
  ASSERT_TRUE(fromCompressedImage(msg, 0, &compressed, &error)) << error;
  cv::Mat reused;
  ASSERT_TRUE(decodeToBgr(compressed, &reused, &error)) << error;
  const uint8_t* buffer = reused.data;
  ASSERT_TRUE(decodeToBgr(compressed, &reused, &error)) << error;
  EXPECT_EQ(reused.data, buffer);  // the writer thread's buffer, no new allocation

  ImageFrame raw;
  raw.bgr = cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat untouched = raw.bgr.clone();
  cv::Mat shared;
  ASSERT_TRUE(decodeToBgr(raw, &shared, &error)) << error;  // shares raw's pixels
  ASSERT_TRUE(decodeToBgr(compressed, &shared, &error)) << error;
  EXPECT_NE(shared.data, raw.bgr.data);
  EXPECT_EQ(cv::norm(raw.bgr, untouched, cv::NORM_INF), 0.0);
}

TEST(CompressedFrame, DecodeToRgbIsTheBgrDecodeWithChannelsSwapped) {
  const auto msg = compressedMessage(jpegOf(testPattern(64, 48)), "jpeg");
  ImageFrame frame;
  std::string error;
  ASSERT_TRUE(fromCompressedImage(msg, 0, &frame, &error)) << error;
  for (const auto method : {JpegDecodeMethod::kAccurate, JpegDecodeMethod::kFast}) {
    cv::Mat bgr, rgb, swapped;
    ASSERT_TRUE(decodeToBgr(frame, &bgr, &error, method)) << error;
    ASSERT_TRUE(decodeToRgb(frame, &rgb, &error, method)) << error;
    cv::cvtColor(bgr, swapped, cv::COLOR_BGR2RGB);
    EXPECT_EQ(cv::norm(rgb, swapped, cv::NORM_INF), 0.0);
  }
  ImageFrame raw;
  raw.bgr = testPattern(8, 4);
  cv::Mat rgb;
  EXPECT_FALSE(decodeToRgb(raw, &rgb, &error));
}
