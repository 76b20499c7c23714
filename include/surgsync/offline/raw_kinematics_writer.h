// Binary kinematic log writer: one file per topic, fixed-size little-endian records
// (format: docs/raw_log_format.md). Appends are buffered and handed to the kernel at least every
// flush period, so a kill -9 loses at most that much. A write error (disk full) never throws out of
// append/flush/close (they run on callback and timer threads): the first one is latched
// (writeError()), the file keeps what reached it, and later records are counted as lost.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "surgsync/dvrk/interface.h"

namespace surgsync {
namespace offline {

constexpr char kKinLogMagic[8] = {'S', 'S', 'K', 'I', 'N', 'L', 'O', 'G'};
constexpr uint16_t kKinLogVersion = 1;
constexpr size_t kKinLogMaxGroups = 4;
constexpr size_t kKinLogFixedHeaderBytes = 40;
constexpr size_t kKinLogRecordStampBytes = 16;  // header stamp ns + receive ns

// A log's message_type is dvrk::MessageKind, whose values are the format's codes (JointState 1,
// Pose 2, Twist 3, Contact 4); kImage has no kinematic log.

// Value counts of each group, in the type's fixed group order (see the format document).
struct KinLogLayout {
  dvrk::MessageKind message_type;
  std::vector<uint32_t> group_counts;

  size_t valueCount() const;
  size_t recordBytes() const;
};

// The group layout of a message type: JointState (position, velocity, effort) with joint_count
// each; Pose (3, 4); Twist (3, 3); Contact (1). joint_count is ignored for the fixed types.
KinLogLayout kinLogLayoutFor(dvrk::MessageKind type, uint32_t joint_count);

// Serialized header for a topic (exposed for tests and for readers of the format).
std::vector<char> encodeKinLogHeader(const KinLogLayout& layout, const std::string& topic);

class RawKinematicsWriter {
 public:
  // Creates (truncates) the file and writes the header; throws std::runtime_error on failure.
  RawKinematicsWriter(const std::string& path, const std::string& topic, const KinLogLayout& layout,
                      int64_t flush_period_ns);
  ~RawKinematicsWriter();
  RawKinematicsWriter(const RawKinematicsWriter&) = delete;
  RawKinematicsWriter& operator=(const RawKinematicsWriter&) = delete;

  // values.size() must equal layout.valueCount() (else std::invalid_argument); missing values are
  // NaN (the caller pads). Flushes when the oldest buffered record is older than the flush period
  // (by now_ns). After a write error the record is only counted in recordsLost().
  void append(int64_t stamp_ns, int64_t receive_ns, const std::vector<double>& values, int64_t now_ns);
  // Hands buffered records to the kernel; called by a periodic timer so that a quiet topic is
  // flushed too. Safe from any thread.
  void flush();
  // Flush, fsync and close; idempotent.
  void close();

  const std::string& path() const { return path_; }
  uint64_t recordCount() const;  // records buffered or handed to the kernel (not the lost ones)
  uint64_t recordsLost() const;  // buffered when a write failed, or appended after it
  std::string writeError() const;  // "cannot write <path>: <strerror>", empty while none
  uint64_t bytesWritten() const;  // header + records handed to the kernel or buffered
  int64_t firstStampNs() const;   // 0 when no record yet
  int64_t lastStampNs() const;

 private:
  void flushLocked();

  std::string path_;
  KinLogLayout layout_;
  int64_t flush_period_ns_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::vector<char> buffer_;
  int64_t oldest_buffered_ns_ = 0;
  uint64_t record_count_ = 0;
  uint64_t bytes_written_ = 0;
  int64_t first_stamp_ns_ = 0;
  int64_t last_stamp_ns_ = 0;
  int64_t last_flushed_stamp_ns_ = 0;
  uint64_t records_lost_ = 0;
  std::string write_error_;
};

}  // namespace offline
}  // namespace surgsync
