#include "surgsync/offline/kinematic_stream_log.h"

#include <limits>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace surgsync {
namespace offline {
namespace {

constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

// Appends `source` padded with NaN (or cut) to `count` values; false when the length differed.
template <typename Container>
bool appendGroup(const Container& source, uint32_t count, std::vector<double>* values) {
  for (uint32_t i = 0; i < count; ++i) values->push_back(i < source.size() ? source[i] : kMissing);
  return source.size() == count;
}

}  // namespace

KinLogLayout layoutOfFirstSample(dvrk::MessageKind type, const recorder::KinematicSample& sample) {
  const auto* joints = std::get_if<recorder::JointStateData>(&sample.data);
  if (type != dvrk::MessageKind::kJointState || !joints) return kinLogLayoutFor(type, 0);
  return {type,
          {static_cast<uint32_t>(joints->position.size()), static_cast<uint32_t>(joints->velocity.size()),
           static_cast<uint32_t>(joints->effort.size())}};
}

bool kinematicRecordValues(const recorder::KinematicSample& sample, const KinLogLayout& layout,
                           std::vector<double>* values) {
  values->clear();
  const auto& counts = layout.group_counts;
  return std::visit(
      [&](const auto& data) {
        using Data = std::decay_t<decltype(data)>;
        if constexpr (std::is_same_v<Data, recorder::JointStateData>) {
          const bool position = appendGroup(data.position, counts.at(0), values);
          const bool velocity = appendGroup(data.velocity, counts.at(1), values);
          const bool effort = appendGroup(data.effort, counts.at(2), values);
          return layout.message_type == dvrk::MessageKind::kJointState && position && velocity && effort;
        } else if constexpr (std::is_same_v<Data, recorder::PoseData>) {
          appendGroup(data.position, counts.at(0), values);
          appendGroup(data.orientation, counts.at(1), values);
          return layout.message_type == dvrk::MessageKind::kPose;
        } else {
          appendGroup(data.linear, counts.at(0), values);
          appendGroup(data.angular, counts.at(1), values);
          return layout.message_type == dvrk::MessageKind::kTwist;
        }
      },
      sample.data);
}

KinematicStreamLog::KinematicStreamLog(std::string path, std::string topic, dvrk::MessageKind type,
                                       int64_t flush_period_ns)
    : path_(std::move(path)), topic_(std::move(topic)), type_(type), flush_period_ns_(flush_period_ns) {}

RawKinematicsWriter* KinematicStreamLog::writerFor(const KinLogLayout& layout) {
  if (!writer_ && create_error_.empty()) {
    try {
      writer_ = std::make_unique<RawKinematicsWriter>(path_, topic_, layout, flush_period_ns_);
      layout_ = layout;
    } catch (const std::runtime_error& error) {
      create_error_ = error.what();
    }
  }
  if (!writer_) ++samples_lost_;
  return writer_.get();
}

bool KinematicStreamLog::append(const recorder::KinematicSample& sample, int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  RawKinematicsWriter* writer = writer_ ? writer_.get() : writerFor(layoutOfFirstSample(type_, sample));
  if (!writer) return true;
  const bool matches = kinematicRecordValues(sample, layout_, &values_);
  if (!matches) ++length_mismatches_;
  writer->append(sample.stamp_ns, sample.receive_ns, values_, now_ns);
  return matches;
}

bool KinematicStreamLog::append(const recorder::ContactSample& sample, int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  RawKinematicsWriter* writer = writer_ ? writer_.get() : writerFor(kinLogLayoutFor(type_, 0));
  if (!writer) return true;
  values_.assign(1, sample.in_contact ? 1.0 : 0.0);
  writer->append(sample.stamp_ns, sample.receive_ns, values_, now_ns);
  return type_ == dvrk::MessageKind::kContact;
}

void KinematicStreamLog::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (writer_) writer_->flush();
}

void KinematicStreamLog::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (writer_) writer_->close();
}

KinematicStreamStats KinematicStreamLog::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  KinematicStreamStats stats;
  stats.length_mismatches = length_mismatches_;
  stats.samples_lost = samples_lost_;
  stats.write_error = create_error_;
  if (writer_) {
    stats.samples_lost += writer_->recordsLost();
    stats.write_error = writer_->writeError();
    stats.samples = writer_->recordCount();
    stats.bytes = writer_->bytesWritten();
    stats.first_stamp_ns = writer_->firstStampNs();
    stats.last_stamp_ns = writer_->lastStampNs();
  }
  return stats;
}

}  // namespace offline
}  // namespace surgsync
