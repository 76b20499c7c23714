#include "surgsync/offline/raw_kinematics_writer.h"

#include "surgsync/offline/posix_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace surgsync {
namespace offline {
namespace {

// Explicit little-endian encoding, independent of the host's byte order.
template <typename UInt>
void appendLittleEndian(std::vector<char>& out, UInt value) {
  for (size_t i = 0; i < sizeof(UInt); ++i) {
    out.push_back(static_cast<char>((static_cast<uint64_t>(value) >> (8 * i)) & 0xFF));
  }
}

void appendInt64(std::vector<char>& out, int64_t value) {
  appendLittleEndian<uint64_t>(out, static_cast<uint64_t>(value));
}

void appendFloat64(std::vector<char>& out, double value) {
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  appendLittleEndian<uint64_t>(out, bits);
}

}  // namespace

size_t KinLogLayout::valueCount() const {
  size_t count = 0;
  for (uint32_t group_count : group_counts) count += group_count;
  return count;
}

size_t KinLogLayout::recordBytes() const { return kKinLogRecordStampBytes + 8 * valueCount(); }

KinLogLayout kinLogLayoutFor(dvrk::MessageKind type, uint32_t joint_count) {
  switch (type) {
    case dvrk::MessageKind::kJointState:
      return {type, {joint_count, joint_count, joint_count}};
    case dvrk::MessageKind::kPose:
      return {type, {3, 4}};
    case dvrk::MessageKind::kTwist:
      return {type, {3, 3}};
    case dvrk::MessageKind::kContact:
      return {type, {1}};
    case dvrk::MessageKind::kImage:
      break;
  }
  throw std::invalid_argument("unknown kinematic message type");
}

std::vector<char> encodeKinLogHeader(const KinLogLayout& layout, const std::string& topic) {
  if (layout.group_counts.empty() || layout.group_counts.size() > kKinLogMaxGroups) {
    throw std::invalid_argument("kinematic log layout needs 1.." + std::to_string(kKinLogMaxGroups) +
                                " groups");
  }
  const size_t unpadded = kKinLogFixedHeaderBytes + topic.size();
  const size_t header_bytes = (unpadded + 7) / 8 * 8;
  std::vector<char> header(kKinLogMagic, kKinLogMagic + sizeof(kKinLogMagic));
  appendLittleEndian<uint16_t>(header, kKinLogVersion);
  appendLittleEndian<uint16_t>(header, static_cast<uint16_t>(layout.message_type));
  appendLittleEndian<uint16_t>(header, static_cast<uint16_t>(layout.group_counts.size()));
  appendLittleEndian<uint16_t>(header, static_cast<uint16_t>(header_bytes));
  appendLittleEndian<uint32_t>(header, static_cast<uint32_t>(layout.recordBytes()));
  appendLittleEndian<uint32_t>(header, static_cast<uint32_t>(topic.size()));
  for (size_t i = 0; i < kKinLogMaxGroups; ++i) {
    appendLittleEndian<uint32_t>(header, i < layout.group_counts.size() ? layout.group_counts[i] : 0);
  }
  header.insert(header.end(), topic.begin(), topic.end());
  header.resize(header_bytes, '\0');
  return header;
}

RawKinematicsWriter::RawKinematicsWriter(const std::string& path, const std::string& topic,
                                         const KinLogLayout& layout, int64_t flush_period_ns)
    : path_(path), layout_(layout), flush_period_ns_(flush_period_ns) {
  const std::vector<char> header = encodeKinLogHeader(layout, topic);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
  writeAllOrThrow(fd_, header.data(), header.size(), path_);
  bytes_written_ = header.size();
  buffer_.reserve(64 * layout_.recordBytes());
}

RawKinematicsWriter::~RawKinematicsWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor cannot report; close() is called explicitly on every normal path.
  }
}

void RawKinematicsWriter::append(int64_t stamp_ns, int64_t receive_ns, const std::vector<double>& values,
                                 int64_t now_ns) {
  if (values.size() != layout_.valueCount()) {
    throw std::invalid_argument(path_ + ": record has " + std::to_string(values.size()) +
                                " values, layout says " + std::to_string(layout_.valueCount()));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ < 0) return;  // closed: late callbacks after stop are ignored
  if (!write_error_.empty()) {
    ++records_lost_;
    return;
  }
  if (buffer_.empty()) oldest_buffered_ns_ = now_ns;
  appendInt64(buffer_, stamp_ns);
  appendInt64(buffer_, receive_ns);
  for (double value : values) appendFloat64(buffer_, value);
  if (record_count_ == 0) first_stamp_ns_ = stamp_ns;
  last_stamp_ns_ = stamp_ns;
  ++record_count_;
  bytes_written_ += layout_.recordBytes();
  if (now_ns - oldest_buffered_ns_ >= flush_period_ns_) flushLocked();
}

void RawKinematicsWriter::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  flushLocked();
}

void RawKinematicsWriter::flushLocked() {
  if (fd_ < 0 || buffer_.empty() || !write_error_.empty()) return;
  try {
    writeAllOrThrow(fd_, buffer_.data(), buffer_.size(), path_);
    last_flushed_stamp_ns_ = last_stamp_ns_;
  } catch (const std::runtime_error& error) {
    // Part of the buffer may have reached the file: the reader cuts a partial last record.
    write_error_ = error.what();
    const uint64_t buffered = buffer_.size() / layout_.recordBytes();
    records_lost_ += buffered;
    record_count_ -= buffered;
    bytes_written_ -= buffer_.size();
    last_stamp_ns_ = last_flushed_stamp_ns_;
    if (record_count_ == 0) first_stamp_ns_ = 0;
  }
  buffer_.clear();
}

void RawKinematicsWriter::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ < 0) return;
  flushLocked();
  ::fsync(fd_);
  ::close(fd_);
  fd_ = -1;
}

uint64_t RawKinematicsWriter::recordCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return record_count_;
}

uint64_t RawKinematicsWriter::bytesWritten() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_written_;
}

uint64_t RawKinematicsWriter::recordsLost() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return records_lost_;
}

std::string RawKinematicsWriter::writeError() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return write_error_;
}

int64_t RawKinematicsWriter::firstStampNs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_stamp_ns_;
}

int64_t RawKinematicsWriter::lastStampNs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_stamp_ns_;
}

}  // namespace offline
}  // namespace surgsync
