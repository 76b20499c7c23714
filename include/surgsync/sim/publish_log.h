// Record of every message a simulator node published, for tests that need "the true nearest
// sample". Reader: src/surgsync/sim/publish_log.py (reads versions 1 and 2). Format version 2,
// little-endian:
//   header  : 8 bytes magic "SSPUBLOG", uint32 version (2), uint32 topic_count,
//             then per topic: uint16 byte length + UTF-8 topic name (topic id = its index)
//   records : 40 bytes each, packed: uint32 topic_id, int64 stamp_ns (header.stamp as
//             published, 0 for an injected zero stamp), int64 sample_ns (the true sample or
//             capture time), int64 publish_wall_ns (system clock just before publish()),
//             int64 pixel_ns (frames: the capture time the pixels show and their time code
//             encodes; = sample_ns except for replayed JPEG frames; kinematics: = sample_ns),
//             int32 loop_index (replayed JPEG frames: the loop frame published; else -1)
// Version 1 had the first four fields only (28-byte records).
// A file whose size minus the header is not a multiple of the record size ends in a truncated
// record.
#pragma once
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

namespace surgsync {
namespace sim {

constexpr char kPublishLogMagic[8] = {'S', 'S', 'P', 'U', 'B', 'L', 'O', 'G'};
constexpr uint32_t kPublishLogVersion = 2;
constexpr size_t kPublishLogRecordBytes = 40;

class PublishLogWriter {
 public:
  // Throws std::runtime_error when the file cannot be created.
  PublishLogWriter(const std::string& path, const std::vector<std::string>& topics);
  ~PublishLogWriter();
  PublishLogWriter(const PublishLogWriter&) = delete;
  PublishLogWriter& operator=(const PublishLogWriter&) = delete;

  // pixel_ns < 0: the same as sample_ns (anything rendered or sampled at its true time).
  void record(uint32_t topic_id, int64_t stamp_ns, int64_t sample_ns, int64_t publish_wall_ns,
              int64_t pixel_ns = -1, int32_t loop_index = -1);
  void flush();

 private:
  std::mutex mutex_;
  std::FILE* file_;
};

}  // namespace sim
}  // namespace surgsync
