// CameraRecorder and the video encoders: frames in, video + timetable out, drops counted.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "surgsync/offline/camera_recorder.h"
#include "surgsync/offline/json_lines_writer.h"
#include "surgsync/offline/video_encoder.h"

using namespace surgsync::offline;
using surgsync::recorder::ImageFrame;

namespace {

std::string tempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

ImageFrame makeFrame(int index, int width = 64, int height = 48) {
  ImageFrame frame;
  frame.stamp_ns = 1000000000LL + index * 16666667LL;
  frame.receive_ns = frame.stamp_ns + 2000000;
  frame.bgr = cv::Mat(height, width, CV_8UC3, cv::Scalar(index * 10 % 256, 100, 200));
  cv::rectangle(frame.bgr, cv::Rect(index % width, 5, 8, 8), cv::Scalar(0, 0, 0), cv::FILLED);
  return frame;
}

// Frame i as a compressed camera delivers it: JPEG bytes held by `owner` (the message), no pixels.
ImageFrame makeCompressedFrame(int index, std::vector<uint8_t>* jpeg_out = nullptr) {
  ImageFrame raw = makeFrame(index);
  auto jpeg = std::make_shared<std::vector<uint8_t>>();
  cv::imencode(".jpg", raw.bgr, *jpeg, {cv::IMWRITE_JPEG_QUALITY, 75});
  if (jpeg_out) *jpeg_out = *jpeg;
  ImageFrame frame;
  frame.stamp_ns = raw.stamp_ns;
  frame.receive_ns = raw.receive_ns;
  frame.jpeg_data = jpeg->data();
  frame.jpeg_size = jpeg->size();
  frame.width = raw.bgr.cols;
  frame.height = raw.bgr.rows;
  frame.owner = jpeg;
  return frame;
}

CameraRecorderOptions optionsFor(const std::string& camera, const std::string& codec) {
  CameraRecorderOptions options;
  options.camera = camera;
  options.video_path = tempPath(camera + findVideoCodec(codec)->extension);
  options.timetable_path = tempPath(camera + "_timetable.json");
  options.dropped_path = tempPath(camera + "_dropped.json");
  options.encoder.codec = codec;
  options.queue_capacity = 100;
  return options;
}

}  // namespace

TEST(JsonLinesWriter, LinesWhileOpenListAfterFinalize) {
  const std::string path = tempPath("lines.json");
  JsonLinesWriter writer(path);
  writer.append({{"frame", 0}});
  writer.append({{"frame", 1}});
  EXPECT_EQ(readText(path), "{\"frame\":0}\n{\"frame\":1}\n");  // flushed line by line
  writer.finalize();
  const auto list = nlohmann::json::parse(readText(path));
  ASSERT_TRUE(list.is_array());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[1]["frame"], 1);
  EXPECT_EQ(writer.entryCount(), 2u);
}

TEST(JsonLinesWriter, EmptyFinalizesToEmptyList) {
  const std::string path = tempPath("empty_lines.json");
  JsonLinesWriter writer(path);
  writer.finalize();
  EXPECT_TRUE(nlohmann::json::parse(readText(path)).empty());
}

TEST(VideoCodecTable, UnknownCodecListsTheValidOnes) {
  VideoEncoderOptions options;
  options.codec = "h265";
  try {
    makeVideoEncoder(options);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("mjpeg, ffv1"), std::string::npos) << error.what();
  }
  options.codec = "mjpeg";
  options.jpeg_quality = 0;
  EXPECT_THROW(makeVideoEncoder(options), std::invalid_argument);
}

TEST(CameraRecorder, MjpegEveryFrameWithTimetableAndByteRanges) {
  const CameraRecorderOptions options = optionsFor("left", "mjpeg");
  CameraRecorder recorder(options, nullptr, nullptr);
  for (int i = 0; i < 20; ++i) recorder.push(makeFrame(i));
  recorder.stop();
  const CameraRecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.frames_received, 20u);
  EXPECT_EQ(stats.frames_written, 20u);
  EXPECT_EQ(stats.frames_dropped, 0u);
  EXPECT_EQ(stats.width, 64);

  const auto timetable = nlohmann::json::parse(readText(options.timetable_path));
  ASSERT_EQ(timetable.size(), 20u);
  const std::string video = readText(options.video_path);
  EXPECT_EQ(stats.bytes_written, video.size());
  for (int i = 0; i < 20; ++i) {
    const auto& entry = timetable[i];
    EXPECT_EQ(entry["frame"], i);
    EXPECT_EQ(entry["timestamp_ns"].get<int64_t>(), makeFrame(i).stamp_ns);
    EXPECT_EQ(entry["receive_ns"].get<int64_t>(), makeFrame(i).receive_ns);
    const std::vector<unsigned char> jpeg(video.begin() + entry["byte_offset"].get<int64_t>(),
                                          video.begin() + entry["byte_offset"].get<int64_t>() +
                                              entry["byte_size"].get<int64_t>());
    const cv::Mat decoded = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    ASSERT_EQ(decoded.size(), cv::Size(64, 48));
    // Lossy, but clearly this frame: nearer to frame i than to its neighbour (blue differs by 10).
    const double error_own = cv::norm(decoded, makeFrame(i).bgr, cv::NORM_L1) / decoded.total();
    const double error_next = cv::norm(decoded, makeFrame(i + 1).bgr, cv::NORM_L1) / decoded.total();
    EXPECT_LT(error_own, 6.0);  // summed over the 3 channels
    EXPECT_LT(error_own, error_next);
  }
}

TEST(CameraRecorder, Ffv1IsBitExact) {
  const CameraRecorderOptions options = optionsFor("side1", "ffv1");
  CameraRecorder recorder(options, nullptr, nullptr);
  for (int i = 0; i < 5; ++i) recorder.push(makeFrame(i));
  recorder.stop();
  EXPECT_EQ(recorder.stats().frames_written, 5u);
  cv::VideoCapture capture(options.video_path, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  cv::Mat decoded;
  int count = 0;
  while (capture.read(decoded)) {
    EXPECT_EQ(cv::norm(decoded, makeFrame(count).bgr, cv::NORM_INF), 0.0) << "frame " << count;
    ++count;
  }
  EXPECT_EQ(count, 5);
}

TEST(CameraRecorder, MjpegStoresACompressedCamerasJpegByteForByte) {
  const CameraRecorderOptions options = optionsFor("right", "mjpeg");
  CameraRecorder recorder(options, nullptr, nullptr);
  std::vector<std::vector<uint8_t>> published(6);
  for (int i = 0; i < 6; ++i) recorder.push(makeCompressedFrame(i, &published[i]));
  recorder.stop();
  const CameraRecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.frames_written, 6u);
  EXPECT_EQ(stats.width, 64);  // from the JPEG header
  EXPECT_EQ(stats.height, 48);
  const auto timetable = nlohmann::json::parse(readText(options.timetable_path));
  const std::string video = readText(options.video_path);
  size_t expected_offset = 0;
  for (int i = 0; i < 6; ++i) {
    const auto& entry = timetable[i];
    EXPECT_EQ(entry["byte_offset"].get<size_t>(), expected_offset);
    ASSERT_EQ(entry["byte_size"].get<size_t>(), published[i].size());
    // Neither decoded nor re-encoded (the encoder's quality 90 would give other bytes).
    EXPECT_EQ(video.compare(expected_offset, published[i].size(),
                            reinterpret_cast<const char*>(published[i].data()), published[i].size()),
              0)
        << "frame " << i;
    expected_offset += published[i].size();
  }
  EXPECT_EQ(video.size(), expected_offset);
}

TEST(CameraRecorder, Ffv1DecodesACompressedCamerasJpeg) {
  const CameraRecorderOptions options = optionsFor("side1", "ffv1");
  CameraRecorder recorder(options, nullptr, nullptr);
  std::vector<std::vector<uint8_t>> published(3);
  for (int i = 0; i < 3; ++i) recorder.push(makeCompressedFrame(i, &published[i]));
  recorder.stop();
  EXPECT_EQ(recorder.stats().frames_written, 3u);
  cv::VideoCapture capture(options.video_path, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  cv::Mat decoded;
  int count = 0;
  while (capture.read(decoded)) {  // lossless: exactly the JPEG's decoded pixels
    EXPECT_EQ(cv::norm(decoded, cv::imdecode(published[count], cv::IMREAD_COLOR), cv::NORM_INF), 0.0);
    ++count;
  }
  EXPECT_EQ(count, 3);
}

TEST(CameraRecorder, UndecodableJpegIsDroppedAndTheCameraGoesOn) {
  const CameraRecorderOptions options = optionsFor("side1", "ffv1");
  CameraRecorder recorder(options, nullptr, nullptr);
  recorder.push(makeCompressedFrame(0));
  ImageFrame broken = makeCompressedFrame(1);
  auto garbage = std::make_shared<std::vector<uint8_t>>(broken.jpeg_data, broken.jpeg_data + 40);
  garbage->resize(400, 0x55);  // a header, then noise: does not decode
  broken.jpeg_data = garbage->data();
  broken.jpeg_size = garbage->size();
  broken.owner = garbage;
  recorder.push(broken);
  recorder.push(makeCompressedFrame(2));
  recorder.stop();
  EXPECT_EQ(recorder.stats().frames_written, 2u);
  EXPECT_EQ(recorder.stats().frames_dropped, 1u);
  const auto dropped = nlohmann::json::parse(readText(options.dropped_path));
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0]["reason"], "undecodable_jpeg");
}

TEST(CameraRecorder, FrameOfAnotherSizeIsDroppedAndCounted) {
  const CameraRecorderOptions options = optionsFor("right", "mjpeg");
  std::vector<std::string> reasons;
  std::mutex reasons_mutex;
  CameraRecorder recorder(
      options,
      [&](const std::string&, FrameDropReason reason, int64_t, uint64_t) {
        std::lock_guard<std::mutex> lock(reasons_mutex);
        reasons.push_back(frameDropReasonName(reason));
      },
      nullptr);
  recorder.push(makeFrame(0));
  recorder.push(makeFrame(1, 32, 32));
  recorder.push(makeFrame(2));
  recorder.stop();
  EXPECT_EQ(recorder.stats().frames_written, 2u);
  EXPECT_EQ(recorder.stats().frames_dropped, 1u);
  ASSERT_EQ(reasons.size(), 1u);
  EXPECT_EQ(reasons[0], "size_changed");
  const auto dropped = nlohmann::json::parse(readText(options.dropped_path));
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0]["timestamp_ns"].get<int64_t>(), makeFrame(1).stamp_ns);
  EXPECT_EQ(nlohmann::json::parse(readText(options.timetable_path))[1]["timestamp_ns"].get<int64_t>(),
            makeFrame(2).stamp_ns);
}

TEST(CameraRecorder, LateFramesAfterStopAreIgnored) {
  CameraRecorder recorder(optionsFor("late", "mjpeg"), nullptr, nullptr);
  recorder.push(makeFrame(0));
  recorder.stop();
  recorder.push(makeFrame(1));
  recorder.stop();  // idempotent
  EXPECT_EQ(recorder.stats().frames_received, 1u);
  EXPECT_EQ(recorder.stats().frames_written, 1u);
}

namespace {

// An encoder whose write() waits until the test opens the gate: the queue fills deterministically.
class GatedEncoder : public VideoEncoder {
 public:
  void open(const std::string&, int, int, double) override {}
  EncodedFrameLocation write(const cv::Mat&) override {
    std::unique_lock<std::mutex> lock(mutex_);
    ++entered_;
    changed_.notify_all();
    changed_.wait(lock, [this] { return open_; });
    return {};
  }
  void close() override {}
  uint64_t bytesWritten() const override { return 0; }

  void waitUntilEntered(int count) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return entered_ >= count; });
  }
  void openGate() {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int entered_ = 0;
  bool open_ = false;
};

}  // namespace

// Pushed:   0 1 2 3 4        (encoder busy with 0; queue holds 2)
// Queued:   . 1 2 x x
// Written:  0 1 2            dropped: 3 4 (queue_full), each counted and reported
TEST(CameraRecorder, FullQueueDropsAreCountedAndReported) {
  CameraRecorderOptions options = optionsFor("gated", "mjpeg");
  options.queue_capacity = 2;
  auto encoder = std::make_unique<GatedEncoder>();
  GatedEncoder* gate = encoder.get();
  std::vector<uint64_t> drop_counts;
  CameraRecorder recorder(
      options, std::move(encoder),
      [&](const std::string& camera, FrameDropReason reason, int64_t, uint64_t so_far) {
        EXPECT_EQ(camera, "gated");
        EXPECT_EQ(reason, FrameDropReason::QueueFull);
        drop_counts.push_back(so_far);
      },
      nullptr);
  recorder.push(makeFrame(0));
  gate->waitUntilEntered(1);
  for (int i = 1; i < 5; ++i) recorder.push(makeFrame(i));
  gate->openGate();
  recorder.stop();
  const CameraRecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.frames_received, 5u);
  EXPECT_EQ(stats.frames_written, 3u);
  EXPECT_EQ(stats.frames_dropped, 2u);
  EXPECT_EQ(stats.max_queue_depth, 2u);
  EXPECT_EQ(drop_counts, (std::vector<uint64_t>{1, 2}));
  const auto dropped = nlohmann::json::parse(readText(options.dropped_path));
  ASSERT_EQ(dropped.size(), 2u);
  EXPECT_EQ(dropped[0]["reason"], "queue_full");
  EXPECT_EQ(dropped[1]["timestamp_ns"].get<int64_t>(), makeFrame(4).stamp_ns);
}

// Stamps:   0 10 20 . . 50 60 . 80   (period 10; gaps of 3 and 2 periods)
// Missing:  2 + 1 = 3
TEST(EstimateMissingFrames, GapsOfWholePeriods) {
  EXPECT_EQ(estimateMissingFrames({0, 10, 20, 50, 60, 80}), 3u);
  EXPECT_EQ(estimateMissingFrames({0, 10, 21, 29, 40}), 0u);  // jitter is not a gap
  EXPECT_EQ(estimateMissingFrames({0, 40}), 0u);              // too few to know the period
}
