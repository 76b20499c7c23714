// One kinematic or contact topic of the raw logger: converts plain samples to log records and owns
// the topic's RawKinematicsWriter, created at the first sample (joint counts come from it).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "surgsync/offline/raw_kinematics_writer.h"
#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace offline {

// Record values of a sample in the layout's group order; entries the message lacks are NaN.
// Returns false (values still filled) when the sample's lengths differ from the layout.
bool kinematicRecordValues(const recorder::KinematicSample& sample, const KinLogLayout& layout,
                           std::vector<double>* values);
// The layout a topic's first sample fixes: for joint states the length of each of position,
// velocity and effort as that message has them (the dVRK may leave effort empty: that group is then
// 0 long, not NaN-filled); the fixed layout for the other types.
KinLogLayout layoutOfFirstSample(dvrk::MessageKind type, const recorder::KinematicSample& sample);

struct KinematicStreamStats {
  uint64_t samples = 0;
  uint64_t bytes = 0;
  uint64_t length_mismatches = 0;
  uint64_t samples_lost = 0;  // not logged after a write error (disk full)
  std::string write_error;    // the first write error, empty while none
  int64_t first_stamp_ns = 0;
  int64_t last_stamp_ns = 0;
};

class KinematicStreamLog {
 public:
  KinematicStreamLog(std::string path, std::string topic, dvrk::MessageKind type, int64_t flush_period_ns);

  // Thread-safe. Returns false when the sample's lengths did not match the log's layout (the
  // caller warns, throttled); the record is written either way. Never throws on a write error
  // (creating the file included): it is latched in stats().write_error, later samples are lost.
  bool append(const recorder::KinematicSample& sample, int64_t now_ns);
  bool append(const recorder::ContactSample& sample, int64_t now_ns);
  void flush();
  void close();
  KinematicStreamStats stats() const;
  const std::string& path() const { return path_; }

 private:
  // The writer, created at the first call; null once creating it failed (error latched).
  RawKinematicsWriter* writerFor(const KinLogLayout& layout);

  std::string path_;
  std::string topic_;
  dvrk::MessageKind type_;
  int64_t flush_period_ns_;
  mutable std::mutex mutex_;
  std::unique_ptr<RawKinematicsWriter> writer_;
  KinLogLayout layout_{dvrk::MessageKind::kContact, {}};  // valid once writer_ exists
  std::vector<double> values_;
  uint64_t length_mismatches_ = 0;
  std::string create_error_;  // creating the file failed (disk full at the first sample)
  uint64_t samples_lost_ = 0;  // samples that found no writer
};

}  // namespace offline
}  // namespace surgsync
