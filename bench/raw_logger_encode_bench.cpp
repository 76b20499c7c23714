// Benchmark of the raw logger's video path without ROS: 1080p frames are pushed at the nominal
// camera rates (stereo 60 Hz + side 30 Hz by default) into one CameraRecorder per camera for a few
// seconds; prints per camera frames pushed / written / dropped, encode ms per frame and the CPU used.
// Separates the logger's own capacity from the ROS transport's. A benchmark, not a test.
//   raw_logger_encode_bench [seconds=10] [codec=mjpeg] [width=1920] [height=1080]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "surgsync/offline/camera_recorder.h"

using surgsync::offline::CameraRecorder;
using surgsync::offline::CameraRecorderOptions;
using surgsync::offline::findVideoCodec;

namespace {

double cpuSeconds() {
  struct rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  const std::string codec = argc > 2 ? argv[2] : "mjpeg";
  const int width = argc > 3 ? std::atoi(argv[3]) : 1920;
  const int height = argc > 4 ? std::atoi(argv[4]) : 1080;
  if (!findVideoCodec(codec) || seconds <= 0 || width < 16 || height < 16) {
    std::fprintf(stderr, "usage: raw_logger_encode_bench [seconds>0] [mjpeg|ffv1] [width] [height]\n");
    return 2;
  }
  // A textured scene (smooth noise, like the simulator's frames), shifted per frame.
  cv::Mat noise(height / 8, width / 8, CV_8UC3);
  cv::randu(noise, 0, 255);
  cv::Mat base;
  cv::resize(noise, base, cv::Size(width, height));
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 8; ++i) {
    cv::Mat shifted;
    const cv::Mat translation = (cv::Mat_<double>(2, 3) << 1, 0, 4 * i, 0, 1, 0);
    cv::warpAffine(base, shifted, translation, base.size());
    frames.push_back(shifted);
  }
  struct Camera {
    std::string name;
    double rate_hz;
    std::unique_ptr<CameraRecorder> recorder;
    uint64_t pushed = 0;
  };
  const std::string dir = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp");
  std::vector<Camera> cameras;
  for (const auto& [name, rate] : std::vector<std::pair<std::string, double>>{{"left", 60}, {"right", 60}, {"side1", 30}}) {
    CameraRecorderOptions options;
    options.camera = name;
    options.video_path = dir + "/raw_logger_encode_bench_" + name + findVideoCodec(codec)->extension;
    options.timetable_path = dir + "/raw_logger_encode_bench_" + name + "_timetable.json";
    options.dropped_path = dir + "/raw_logger_encode_bench_" + name + "_dropped.json";
    options.encoder.codec = codec;
    cameras.push_back({name, rate, std::make_unique<CameraRecorder>(options, nullptr, nullptr)});
  }
  const double cpu_start = cpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(seconds);
  // One clock for all cameras: push each camera's next frame when it is due.
  std::vector<double> next_s(cameras.size(), 0.0);
  while (std::chrono::steady_clock::now() < end) {
    const double now_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (now_s < next_s[c]) continue;
      surgsync::recorder::ImageFrame frame;
      frame.stamp_ns = static_cast<int64_t>(next_s[c] * 1e9);
      frame.receive_ns = static_cast<int64_t>(now_s * 1e9);
      frame.bgr = frames[cameras[c].pushed % frames.size()];
      cameras[c].recorder->push(std::move(frame));
      ++cameras[c].pushed;
      next_s[c] += 1.0 / cameras[c].rate_hz;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  for (Camera& camera : cameras) camera.recorder->stop();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (Camera& camera : cameras) {
    const auto stats = camera.recorder->stats();
    std::printf("%s: %llu pushed at %.0f Hz, %llu written, %llu dropped, %.1f ms/frame encode+write\n",
                camera.name.c_str(), static_cast<unsigned long long>(camera.pushed), camera.rate_hz,
                static_cast<unsigned long long>(stats.frames_written),
                static_cast<unsigned long long>(stats.frames_dropped),
                stats.frames_written ? stats.encode_time_ns / 1e6 / stats.frames_written : 0.0);
  }
  std::printf("%s %dx%d: %.2f CPU cores over %.1f s (incl. draining the queues at the end)\n", codec.c_str(), width,
              height, (cpuSeconds() - cpu_start) / wall_s, wall_s);
  return 0;
}
