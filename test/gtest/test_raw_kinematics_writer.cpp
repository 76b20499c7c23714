// RawKinematicsWriter against the documented byte layout (docs/raw_log_format.md). The Python
// reader reads this writer's output in test/python/test_rawlog_cpp_roundtrip.py.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "surgsync/offline/json_lines_writer.h"
#include "surgsync/offline/posix_file.h"
#include "surgsync/offline/raw_kinematics_writer.h"
#include "surgsync/recorder/file_io.h"

using surgsync::offline::RawKinematicsWriter;
using surgsync::offline::kinLogLayoutFor;

namespace {

constexpr int64_t kFlushPeriodNs = 100000000;  // 100 ms

std::string tempPath(const std::string& name) {
  const char* out_dir = std::getenv("SURGSYNC_KINLOG_OUT");  // set by the Python round-trip test
  const std::string dir = out_dir ? out_dir : ::testing::TempDir();
  return dir + "/" + name;
}

std::vector<unsigned char> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
T readLittleEndian(const std::vector<unsigned char>& bytes, size_t offset) {
  uint64_t value = 0;
  for (size_t i = 0; i < sizeof(T); ++i) value |= static_cast<uint64_t>(bytes.at(offset + i)) << (8 * i);
  T out;
  std::memcpy(&out, &value, sizeof(T));
  return out;
}

off_t fileSize(const std::string& path) {
  struct stat info;
  return ::stat(path.c_str(), &info) == 0 ? info.st_size : -1;
}

// RLIMIT_FSIZE lowered for the scope (standing in for a full disk: write() then fails, EFBIG).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(off_t bytes) {
    ::getrlimit(RLIMIT_FSIZE, &saved_);
    struct rlimit limited = saved_;
    limited.rlim_cur = static_cast<rlim_t>(bytes);
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    ok_ = ::setrlimit(RLIMIT_FSIZE, &limited) == 0;
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_handler_);
  }
  bool ok() const { return ok_; }

 private:
  struct rlimit saved_;
  void (*previous_handler_)(int);
  bool ok_ = false;
};

}  // namespace

TEST(RawKinematicsWriter, HeaderMatchesTheDocumentedLayout) {
  const std::string path = tempPath("header.bin");
  const std::string topic = "/PSM1/measured_js";
  {
    RawKinematicsWriter writer(path, topic, kinLogLayoutFor(surgsync::dvrk::MessageKind::kJointState, 6), kFlushPeriodNs);
    writer.close();
  }
  const auto bytes = readBytes(path);
  ASSERT_EQ(std::string(bytes.begin(), bytes.begin() + 8), "SSKINLOG");
  EXPECT_EQ(readLittleEndian<uint16_t>(bytes, 8), 1);    // version
  EXPECT_EQ(readLittleEndian<uint16_t>(bytes, 10), 1);   // JointState
  EXPECT_EQ(readLittleEndian<uint16_t>(bytes, 12), 3);   // groups
  const uint16_t header_bytes = readLittleEndian<uint16_t>(bytes, 14);
  EXPECT_EQ(header_bytes % 8, 0);
  EXPECT_EQ(readLittleEndian<uint32_t>(bytes, 16), 16u + 8u * 18u);  // record size
  EXPECT_EQ(readLittleEndian<uint32_t>(bytes, 20), topic.size());
  for (size_t group = 0; group < 3; ++group) EXPECT_EQ(readLittleEndian<uint32_t>(bytes, 24 + 4 * group), 6u);
  EXPECT_EQ(readLittleEndian<uint32_t>(bytes, 36), 0u);
  EXPECT_EQ(std::string(bytes.begin() + 40, bytes.begin() + 40 + topic.size()), topic);
  EXPECT_EQ(bytes.size(), header_bytes);  // no records
}

TEST(RawKinematicsWriter, RecordsAreLittleEndianStampsThenValues) {
  const std::string path = tempPath("records.bin");
  RawKinematicsWriter writer(path, "/ECM/measured_cp", kinLogLayoutFor(surgsync::dvrk::MessageKind::kPose, 0), kFlushPeriodNs);
  writer.append(1700000000123456789, 1700000000124000000, {0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 1.0}, 0);
  writer.append(1700000000124456789, 1700000000125000000,
                {0.4, 0.5, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 1.0, 0.0}, 1);
  writer.close();
  const auto bytes = readBytes(path);
  const size_t header_bytes = readLittleEndian<uint16_t>(bytes, 14);
  const size_t record_bytes = 16 + 8 * 7;
  ASSERT_EQ(bytes.size(), header_bytes + 2 * record_bytes);
  EXPECT_EQ(readLittleEndian<int64_t>(bytes, header_bytes), 1700000000123456789);
  EXPECT_EQ(readLittleEndian<int64_t>(bytes, header_bytes + 8), 1700000000124000000);
  EXPECT_DOUBLE_EQ(readLittleEndian<double>(bytes, header_bytes + 16), 0.1);
  EXPECT_DOUBLE_EQ(readLittleEndian<double>(bytes, header_bytes + 24), -0.2);
  EXPECT_TRUE(std::isnan(readLittleEndian<double>(bytes, header_bytes + record_bytes + 32)));
  EXPECT_EQ(writer.recordCount(), 2u);
  EXPECT_EQ(writer.firstStampNs(), 1700000000123456789);
  EXPECT_EQ(writer.lastStampNs(), 1700000000124456789);
  EXPECT_EQ(writer.bytesWritten(), bytes.size());
}

// Buffered:  a....b....c          (appends at 0, 50, 100 ms)
// On disk:   header only until c  (c is 100 ms after a: everything is flushed)
TEST(RawKinematicsWriter, FlushesOnceTheOldestRecordIsAFlushPeriodOld) {
  const std::string path = tempPath("flush.bin");
  RawKinematicsWriter writer(path, "/PSM1/contact", kinLogLayoutFor(surgsync::dvrk::MessageKind::kContact, 0), kFlushPeriodNs);
  const off_t header_size = fileSize(path);
  writer.append(1, 1, {1.0}, 0);
  writer.append(2, 2, {0.0}, 50000000);
  EXPECT_EQ(fileSize(path), header_size) << "records should stay buffered within the flush period";
  writer.append(3, 3, {1.0}, kFlushPeriodNs);
  EXPECT_EQ(fileSize(path), header_size + 3 * 24);
  writer.append(4, 4, {0.0}, kFlushPeriodNs + 1);
  writer.flush();  // the periodic timer's call: a quiet topic reaches the disk too
  EXPECT_EQ(fileSize(path), header_size + 4 * 24);
  writer.close();
}

TEST(RawKinematicsWriter, RejectsAWrongValueCount) {
  RawKinematicsWriter writer(tempPath("count.bin"), "/x", kinLogLayoutFor(surgsync::dvrk::MessageKind::kTwist, 0), kFlushPeriodNs);
  EXPECT_THROW(writer.append(1, 1, {1.0, 2.0}, 0), std::invalid_argument);
}

TEST(RawKinematicsWriter, UnwritablePathThrowsNamingIt) {
  try {
    RawKinematicsWriter writer("/nonexistent-dir/x.bin", "/x", kinLogLayoutFor(surgsync::dvrk::MessageKind::kContact, 0),
                               kFlushPeriodNs);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent-dir/x.bin"), std::string::npos);
  }
}

// A write error (here the file size limit, standing in for a full disk) must not throw out of the
// callback or timer thread: it is latched, what was flushed stays, later records are counted lost.
TEST(RawKinematicsWriter, WriteErrorIsLatchedNotThrownAndFlushedRecordsStay) {
  const std::string path = tempPath("full.bin");
  RawKinematicsWriter writer(path, "/PSM1/contact", kinLogLayoutFor(surgsync::dvrk::MessageKind::kContact, 0), kFlushPeriodNs);
  const off_t header_size = fileSize(path);
  writer.append(1, 1, {1.0}, 0);
  writer.append(2, 2, {0.0}, 0);
  writer.flush();
  {
    FileSizeLimit limit(header_size + 2 * 24);
    ASSERT_TRUE(limit.ok());
    EXPECT_NO_THROW(writer.append(3, 3, {1.0}, 0));
    EXPECT_NO_THROW(writer.append(4, 4, {1.0}, kFlushPeriodNs));  // flushes: fails
    EXPECT_NO_THROW(writer.append(5, 5, {0.0}, kFlushPeriodNs));
    EXPECT_NO_THROW(writer.flush());
    EXPECT_NO_THROW(writer.close());
  }
  EXPECT_NE(writer.writeError().find("cannot write " + path), std::string::npos) << writer.writeError();
  EXPECT_EQ(fileSize(path), header_size + 2 * 24);
  EXPECT_EQ(writer.recordCount(), 2u);
  EXPECT_EQ(writer.recordsLost(), 3u);
  EXPECT_EQ(writer.lastStampNs(), 2);
  EXPECT_EQ(writer.bytesWritten(), static_cast<uint64_t>(header_size + 2 * 24));
}

// A final file that does not fit keeps the old one and leaves no temporary copy taking space.
TEST(WriteFileDurable, AWriteErrorKeepsTheOldFileAndLeavesNoTemporaryFile) {
  const std::string path = tempPath("atomic.json");
  std::string error;
  ASSERT_TRUE(surgsync::recorder::writeFileDurable(path, "old\n", &error)) << error;
  {
    FileSizeLimit limit(64);
    ASSERT_TRUE(limit.ok());
    EXPECT_FALSE(surgsync::recorder::writeFileDurable(path, std::string(1000, 'x'), &error));
  }
  EXPECT_NE(error.find("cannot write"), std::string::npos) << error;
  EXPECT_EQ(fileSize(path), 4);
  const std::filesystem::path target(path);
  EXPECT_EQ(fileSize((target.parent_path() / ("." + target.filename().string() + ".tmp")).string()), -1);
}

TEST(WriteFailureStopReason, NamesAFullDiskAsSuch) {
  const std::string full = std::string("cannot write /d/x.bin: ") + std::strerror(ENOSPC);
  EXPECT_EQ(surgsync::offline::writeFailureStopReason(full), "disk full: " + full);
  const std::string quota = std::string("cannot write /d/x.bin: ") + std::strerror(EDQUOT);
  EXPECT_EQ(surgsync::offline::writeFailureStopReason(quota), "disk full: " + quota);
  EXPECT_EQ(surgsync::offline::writeFailureStopReason("cannot write /d/x.bin: Input/output error"),
            "write failed: cannot write /d/x.bin: Input/output error");
}

// The fixture for the Python reader (test_rawlog_cpp_roundtrip.py): values it recomputes.
TEST(RawKinematicsWriter, WritesFileForPythonReader) {
  const std::string path = tempPath("cpp_joint_state.bin");
  RawKinematicsWriter writer(path, "/PSM2/measured_js", kinLogLayoutFor(surgsync::dvrk::MessageKind::kJointState, 6),
                             kFlushPeriodNs);
  for (int i = 0; i < 100; ++i) {
    std::vector<double> values(18);
    for (int j = 0; j < 18; ++j) values[j] = i * 0.001 + j * 0.1;
    writer.append(1700000000000000000 + i * 1000000LL, 1700000000000500000 + i * 1000000LL, values, i * 1000000LL);
  }
  writer.close();
  EXPECT_EQ(writer.recordCount(), 100u);
}
