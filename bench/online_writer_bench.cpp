// Writer-pool throughput of the online recorder without ROS: synthetic 1080p packets (stereo +
// side camera, PSM1 PSM2 ECM kinematics, contact) written by ClipWriter with N threads, as the
// recorder's writer pool does. Prints packets/s for each thread count and PNG level.
// Usage: rosrun surgsync online_writer_bench [packets [width height]]
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "surgsync/online/clip_writer.h"
#include "surgsync/online/png_encoder.h"
#include "surgsync/recorder/time_units.h"

using namespace surgsync::online;
using namespace surgsync::recorder;
namespace fs = std::filesystem;

namespace {

cv::Mat sceneImage(int width, int height, int seed) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(x / 4 + y / 8 + seed),
                                            static_cast<uint8_t>(128 + (x * y) / 5000),
                                            static_cast<uint8_t>(200 - y / 6));
    }
  }
  cv::Mat noise(image.size(), CV_8UC3);
  cv::RNG(seed).fill(noise, cv::RNG::NORMAL, 0, 6);
  image += noise;
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0);
  return image;
}

Packet syntheticPacket(const std::vector<StreamSpec>& streams, const cv::Mat& image, uint64_t seq) {
  Packet packet;
  packet.seq = seq;
  packet.reference_ns = secToNs(1000) + static_cast<int64_t>(seq) * msToNs(16.7);
  packet.samples.resize(streams.size());
  for (const StreamSpec& spec : streams) {
    if (spec.kind == SampleKind::kImage) {
      ImageFrame frame;
      frame.stamp_ns = packet.reference_ns;
      frame.bgr = image;
      packet.samples[spec.index].emplace(std::move(frame));
    } else if (spec.kind == SampleKind::kContact) {
      packet.samples[spec.index].emplace(ContactSample{packet.reference_ns, 0, false});
    } else {
      KinematicSample k;
      k.stamp_ns = packet.reference_ns;
      if (spec.kind == SampleKind::kJointState) {
        JointStateData js;
        js.position.assign(6, 0.1);
        js.velocity.assign(6, 0.2);
        js.effort.assign(6, 0.3);
        k.data = js;
      } else if (spec.kind == SampleKind::kPose) {
        k.data = PoseData{};
      } else {
        k.data = TwistData{};
      }
      packet.samples[spec.index].emplace(std::move(k));
    }
  }
  return packet;
}

}  // namespace

int main(int argc, char** argv) {
  const int packets = argc > 1 ? std::atoi(argv[1]) : 24;
  const int width = argc > 3 ? std::atoi(argv[2]) : 1920;
  const int height = argc > 3 ? std::atoi(argv[3]) : 1080;
  StreamSelection selection;
  selection.side_camera = true;
  selection.contact_arms = {"PSM1", "PSM2"};
  const auto streams = buildStreams(selection);
  const cv::Mat image = sceneImage(width, height, 1);
  const fs::path root = fs::temp_directory_path() / "surgsync_online_writer_bench";
  std::printf("online writer pool, %d packets of 3 x %dx%d PNG + JSON, %u hardware threads\n",
              packets, width, height, std::thread::hardware_concurrency());
  for (int level : {0, 1}) {
    for (int threads : {1, 2, 4}) {
      fs::remove_all(root);
      ClipWriter writer(streams);
      std::string error;
      if (!writer.open(root.string(), "online", &error)) {
        std::printf("%s\n", error.c_str());
        return 1;
      }
      std::atomic<int> next{0};
      const auto start = std::chrono::steady_clock::now();
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t) {
        pool.emplace_back([&] {
          PngEncoder encoder(PngBackend::kLibdeflate, level);
          for (int seq = next++; seq < packets; seq = next++) {
            NonFiniteCounter nf;
            uint64_t bytes = 0;
            std::string err;
            if (!writer.writeFrame(syntheticPacket(streams, image, seq), &encoder, &nf, &bytes, &err)) {
              std::printf("write failed: %s\n", err.c_str());
            }
          }
        });
      }
      for (std::thread& t : pool) t.join();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("PNG level %d, %d writer thread(s): %6.1f packets/s\n", level, threads, packets / s);
    }
  }
  fs::remove_all(root);
  return 0;
}
