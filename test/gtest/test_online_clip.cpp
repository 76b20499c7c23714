// The clip side of the online recorder without ROS: PNG encoder, per-frame JSON, ClipWriter
// finalization (gaps, partial frames), report statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "surgsync/online/clip_frame.h"
#include "surgsync/online/clip_writer.h"
#include "surgsync/online/latency_stats.h"
#include "surgsync/online/png_encoder.h"
#include "surgsync/online/recording_report.h"
#include "surgsync/recorder/meta_data.h"
#include "surgsync/recorder/time_units.h"

using namespace surgsync::online;
using namespace surgsync::recorder;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

cv::Mat testImage(int seed) {
  cv::Mat image(48, 64, CV_8UC3);
  cv::RNG(seed).fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

StreamSelection smallSelection() {
  StreamSelection selection;
  selection.arms = {"PSM1", "ECM"};
  selection.contact_arms = {"PSM1"};
  return selection;
}

// A packet where every stream has a sample stamped reference + offset(stream index) us.
Packet fullPacket(const std::vector<StreamSpec>& streams, uint64_t seq, int64_t reference_ns) {
  Packet packet;
  packet.seq = seq;
  packet.reference_ns = reference_ns;
  packet.measured_frequency_hz["PSM1"] = 1000.0;
  packet.samples.resize(streams.size());
  for (const StreamSpec& spec : streams) {
    const int64_t stamp_ns = reference_ns + 1000 * spec.index;
    if (spec.kind == SampleKind::kImage) {
      ImageFrame frame;
      frame.stamp_ns = stamp_ns;
      frame.bgr = testImage(static_cast<int>(seq * 10 + spec.index));
      packet.samples[spec.index].emplace(std::move(frame));
    } else if (spec.kind == SampleKind::kContact) {
      packet.samples[spec.index].emplace(ContactSample{stamp_ns, stamp_ns, true});
    } else {
      KinematicSample k;
      k.stamp_ns = stamp_ns;
      k.receive_ns = stamp_ns + 5;
      if (spec.kind == SampleKind::kJointState) {
        JointStateData js;
        js.position.assign(6, 0.25);
        js.velocity.assign(6, 0.5);
        js.effort.assign(6, 0.75);
        k.data = js;
      } else if (spec.kind == SampleKind::kPose) {
        PoseData pose;
        pose.position = {{0.1, 0.2, 0.3}};
        k.data = pose;
      } else {
        TwistData twist;
        twist.linear = {{1, 2, 3}};
        twist.angular = {{4, 5, 6}};
        k.data = twist;
      }
      packet.samples[spec.index].emplace(std::move(k));
    }
  }
  return packet;
}

json readJson(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("surgsync_online_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST(PngEncoder, EveryBackendRoundTripsExactlyInBgrOrder) {
  const cv::Mat image = testImage(3);
  const std::vector<std::pair<PngBackend, int>> settings = {
      {PngBackend::kLibdeflate, 0}, {PngBackend::kLibdeflate, 1}, {PngBackend::kLibdeflate, 6},
      {PngBackend::kFast, 0},       {PngBackend::kFast, 1},       {PngBackend::kFast, 2},
      {PngBackend::kOpenCv, 1}};
  ByteBuffer png;  // reused, as a writer thread does
  for (const auto& [backend, level] : settings) {
    PngEncoder encoder(backend, level);
    std::string error;
    ASSERT_TRUE(encoder.encode(image, &png, &error)) << error;
    const cv::Mat encoded(1, static_cast<int>(png.size()), CV_8UC1, png.data());
    const cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(decoded.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0.0) << static_cast<int>(backend) << " level " << level;
  }
}

TEST(PngEncoder, RejectsNonBgrImages) {
  PngEncoder encoder(PngBackend::kLibdeflate, 1);
  ByteBuffer png;
  std::string error;
  EXPECT_FALSE(encoder.encode(cv::Mat(4, 4, CV_16UC1), &png, &error));
  EXPECT_FALSE(error.empty());
}

TEST(ClipFrame, KinematicJsonHasTheRawClipLayout) {
  const auto streams = buildStreams(smallSelection());
  const Packet packet = fullPacket(streams, 0, secToNs(5));
  NonFiniteCounter nf;
  const json psm = kinematicJson("PSM1", streams, packet, &nf);
  ASSERT_TRUE(psm.is_array());
  ASSERT_EQ(psm.size(), 1u);
  const json& arm = psm[0]["arm"];
  EXPECT_EQ(arm["measured_data"]["measured_js"]["position"].size(), 6u);
  EXPECT_EQ(arm["measured_data"]["measured_cp"]["orientation"].size(), 4u);
  EXPECT_EQ(arm["measured_data"]["measured_cp"]["velocity"], json({1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(arm["measured_data"]["local_measured_cp"]["position"], json({0.1, 0.2, 0.3}));
  EXPECT_TRUE(arm["setpoint_data"].contains("setpoint_cp"));
  EXPECT_EQ(psm[0]["jaw"]["measured_data"]["position"].size(), 6u);  // all joints of that topic
  EXPECT_EQ(psm[0]["measured_frequency"], 1000.0);
  const json ecm = kinematicJson("ECM", streams, packet, &nf);
  EXPECT_FALSE(ecm[0].contains("jaw"));
  EXPECT_FALSE(ecm[0].contains("measured_frequency"));
  EXPECT_EQ(nf.count, 0u);
}

TEST(ClipFrame, NonFiniteValuesAreWrittenAsZeroAndCounted) {
  const auto streams = buildStreams(smallSelection());
  Packet packet = fullPacket(streams, 0, secToNs(5));
  for (const StreamSpec& spec : streams) {
    if (spec.id == "PSM1/measured_js") {
      auto& js = std::get<JointStateData>(std::get<KinematicSample>(*packet.samples[spec.index]).data);
      js.effort[2] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  NonFiniteCounter nf;
  const json psm = kinematicJson("PSM1", streams, packet, &nf);
  EXPECT_EQ(nf.count, 1u);
  EXPECT_EQ(psm[0]["arm"]["measured_data"]["measured_js"]["effort"][2], 0.0);
  EXPECT_EQ(psm.dump().find("NaN"), std::string::npos);
}

TEST(ClipFrame, TimeSynCarriesEveryStampUsed) {
  const auto streams = buildStreams(smallSelection());
  const int64_t reference_ns = secToNs(5) + 123;
  const Packet packet = fullPacket(streams, 0, reference_ns);
  const json ts = timeSynJson(streams, packet);
  EXPECT_EQ(ts["image_left_stamp"], json({{"sec", 5}, {"nsec", 123}}));
  EXPECT_TRUE(ts.contains("image_right_stamp"));
  EXPECT_TRUE(ts["Kinematics_set_1"]["PSM1"]["jaw"].contains("setpoint_stamp"));
  EXPECT_TRUE(ts["Kinematics_set_1"]["ECM"]["measured_data"].contains("local_measured_cp_stamp"));
  EXPECT_FALSE(ts["Kinematics_set_1"]["ECM"].contains("jaw"));
  EXPECT_TRUE(ts["contact_stamps"].contains("PSM1"));
  const json contact = contactJson(streams, packet);
  EXPECT_EQ(contact, json({{"PSM1", 1}, {"PSM2", 0}}));
}

// provisional frames: 0 1 2 3 4 ; 1 is lost (never written), 3 is partial (no time_syn)
// finalize(complete = 0 2 4)  ->  frames 0 1 2 = old 0 2 4, nothing partial left
TEST(ClipWriter, FinalizeRemovesPartialFramesAndRenumbersInOrder) {
  TempDir tmp;
  const auto streams = buildStreams(smallSelection());
  ClipWriter writer(streams);
  std::string error;
  ASSERT_TRUE(writer.open(tmp.path.string(), "online", &error)) << error;
  EXPECT_EQ(fs::path(writer.clipDir()).filename(), "0");
  // Space held for the report of a disk that fills (finalize frees it: checked below).
  EXPECT_EQ(fs::file_size(fs::path(writer.clipDir()) / "time_syn" / ".space_reserve.tmp"), 256u * 1024);
  PngEncoder encoder(PngBackend::kLibdeflate, 1);
  for (uint64_t seq : {0, 2, 3, 4}) {
    NonFiniteCounter nf;
    uint64_t bytes = 0;
    ASSERT_TRUE(writer.writeFrame(fullPacket(streams, seq, secToNs(10 + seq)), &encoder, &nf,
                                  &bytes, &error))
        << error;
    EXPECT_GT(bytes, 0u);
  }
  const fs::path clip = writer.clipDir();
  fs::remove(clip / "time_syn" / "3.json");                         // frame 3 cut short
  std::ofstream(clip / "image" / "left" / ".5.png.tmp") << "partial";  // a write in progress
  ASSERT_TRUE(writer.finalize({0, 2, 4}, &error)) << error;
  for (const FrameFolder& folder : frameFolders(streams)) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(clip / folder.path)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"0" + folder.extension, "1" + folder.extension,
                                               "2" + folder.extension}))
        << folder.path;
  }
  // Renumbered in stamp order: new frame 1 is old frame 2 (stamp 12 s), new 2 is old 4.
  EXPECT_EQ(readJson(clip / "time_syn" / "1.json")["image_left_stamp"]["sec"], 12);
  EXPECT_EQ(readJson(clip / "time_syn" / "2.json")["image_left_stamp"]["sec"], 14);
  const cv::Mat left1 = cv::imread((clip / "image" / "left" / "1.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(left1, testImage(2 * 10 + 0), cv::NORM_INF), 0.0);
  EXPECT_TRUE(fs::exists(clip / ".recording_in_progress"));
  ASSERT_TRUE(writer.markFinished(&error));
  EXPECT_FALSE(fs::exists(clip / ".recording_in_progress"));
  EXPECT_TRUE(fs::is_directory(clip / "hand_eye_calibration"));
  // The next clip gets the next index.
  ClipWriter second(streams);
  ASSERT_TRUE(second.open(tmp.path.string(), "online", &error)) << error;
  EXPECT_EQ(fs::path(second.clipDir()).filename(), "1");
}

// A compressed camera's packet keeps the JPEG; the writer decodes it just before its PNG.
TEST(ClipWriter, CompressedFramesAreDecodedIntoTheirPng) {
  TempDir tmp;
  const auto streams = buildStreams(smallSelection());
  ClipWriter writer(streams);
  std::string error;
  ASSERT_TRUE(writer.open(tmp.path.string(), "online", &error)) << error;
  Packet packet = fullPacket(streams, 0, secToNs(20));
  std::map<std::string, std::vector<uint8_t>> published;
  for (const StreamSpec& spec : streams) {
    if (spec.kind != SampleKind::kImage) continue;
    auto& frame = std::get<ImageFrame>(*packet.samples[spec.index]);
    auto jpeg = std::make_shared<std::vector<uint8_t>>();
    cv::imencode(".jpg", frame.bgr, *jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
    published[spec.id] = *jpeg;
    frame.width = frame.bgr.cols;
    frame.height = frame.bgr.rows;
    frame.bgr = cv::Mat();  // as received: bytes only
    frame.jpeg_data = jpeg->data();
    frame.jpeg_size = jpeg->size();
    frame.owner = jpeg;
  }
  PngEncoder encoder(PngBackend::kLibdeflate, 1);
  NonFiniteCounter nf;
  uint64_t bytes = 0;
  ASSERT_TRUE(writer.writeFrame(packet, &encoder, &nf, &bytes, &error)) << error;
  for (const auto& [id, jpeg] : published) {
    const cv::Mat png = cv::imread((fs::path(writer.clipDir()) / "image" / id / "0.png").string(),
                                   cv::IMREAD_UNCHANGED);
    ASSERT_EQ(png.type(), CV_8UC3) << id;
    EXPECT_EQ(cv::norm(png, cv::imdecode(jpeg, cv::IMREAD_COLOR), cv::NORM_INF), 0.0) << id;
  }
  // A JPEG that does not decode fails the frame, naming the camera (the frame is then removed).
  auto& left = std::get<ImageFrame>(*packet.samples[0]);
  auto garbage = std::make_shared<std::vector<uint8_t>>(left.jpeg_data, left.jpeg_data + 40);
  garbage->resize(300, 0x55);
  left.jpeg_data = garbage->data();
  left.jpeg_size = garbage->size();
  left.owner = garbage;
  packet.seq = 1;
  EXPECT_FALSE(writer.writeFrame(packet, &encoder, &nf, &bytes, &error));
  EXPECT_NE(error.find("left image of packet 1"), std::string::npos) << error;
}

TEST(ReportStats, SummaryMatchesHandComputedValues) {
  const Summary s = summarize({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.p99, 3.0 + 0.97);  // rank 0.99 * 3 = 2.97 -> 3 + 0.97 * (4 - 3)
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_EQ(summarize({}).count, 0u);
}

TEST(ReportStats, RatePerWholeSecondOfReferenceTime) {
  // 10 packets in second 0, 20 in second 1, one at 2.5 s (partial second 2, left out)
  std::vector<int64_t> stamps;
  for (int i = 0; i < 10; ++i) stamps.push_back(msToNs(100 * i));
  for (int i = 0; i < 20; ++i) stamps.push_back(msToNs(1000 + 50 * i));
  stamps.push_back(msToNs(2500));
  const Summary rate = ratePerSecond(stamps);
  EXPECT_EQ(rate.count, 2u);
  EXPECT_DOUBLE_EQ(rate.mean, 15.0);
  EXPECT_DOUBLE_EQ(rate.std, 5.0);
}

TEST(ReportStats, LatencyLeavesOutTheReferenceAndHeldStreams) {
  const auto streams = buildStreams(smallSelection());
  FrameStamps frame;
  frame.reference_ns = secToNs(1);
  frame.stamps_ns.assign(streams.size(), 0);
  for (const StreamSpec& spec : streams) frame.stamps_ns[spec.index] = secToNs(1) - msToNs(2);
  const json report = latencyReport(streams, {frame});
  EXPECT_FALSE(report["per_topic"].contains("left"));
  EXPECT_FALSE(report["per_topic"].contains("PSM1/contact"));
  EXPECT_DOUBLE_EQ(report["per_topic"]["right"]["mean_ms"].get<double>(), 2.0);
  EXPECT_EQ(report["all_topics"]["count"], streams.size() - 2);
}

// The one latency summary of every report (surgsync.latency.summary): these keys, in this order;
// a summary of nothing has count 0 and null figures.
TEST(ReportStats, LatencySummaryHasTheSharedKeys) {
  const json some = latencySummaryJson(summarize({1.0, 3.0}));
  std::vector<std::string> keys;
  for (const auto& item : some.items()) keys.push_back(item.key());
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, (std::vector<std::string>{"count", "max_ms", "mean_ms", "median_ms", "p99_ms", "std_ms"}));
  EXPECT_DOUBLE_EQ(some["mean_ms"].get<double>(), 2.0);
  const json none = latencySummaryJson(summarize({}));
  EXPECT_EQ(none["count"], 0);
  EXPECT_TRUE(none["mean_ms"].is_null() && none["max_ms"].is_null());
}
