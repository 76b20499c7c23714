#include "surgsync/sim/publish_log.h"

#include <cstring>
#include <stdexcept>

namespace surgsync {
namespace sim {
namespace {

template <typename T>
void putLittleEndian(T value, unsigned char* out) {
  using U = std::make_unsigned_t<T>;
  const U bits = static_cast<U>(value);
  for (size_t i = 0; i < sizeof(T); ++i) out[i] = static_cast<unsigned char>(bits >> (8 * i));
}

}  // namespace

PublishLogWriter::PublishLogWriter(const std::string& path, const std::vector<std::string>& topics)
    : file_(std::fopen(path.c_str(), "wb")) {
  if (!file_) {
    throw std::runtime_error("publish log: cannot create '" + path + "': " + std::strerror(errno));
  }
  std::vector<unsigned char> header(kPublishLogMagic, kPublishLogMagic + 8);
  unsigned char word[4];
  putLittleEndian<uint32_t>(kPublishLogVersion, word);
  header.insert(header.end(), word, word + 4);
  putLittleEndian<uint32_t>(static_cast<uint32_t>(topics.size()), word);
  header.insert(header.end(), word, word + 4);
  for (const std::string& topic : topics) {
    putLittleEndian<uint16_t>(static_cast<uint16_t>(topic.size()), word);
    header.insert(header.end(), word, word + 2);
    header.insert(header.end(), topic.begin(), topic.end());
  }
  std::fwrite(header.data(), 1, header.size(), file_);
  std::fflush(file_);
}

PublishLogWriter::~PublishLogWriter() {
  if (file_) std::fclose(file_);
}

void PublishLogWriter::record(uint32_t topic_id, int64_t stamp_ns, int64_t sample_ns,
                              int64_t publish_wall_ns, int64_t pixel_ns, int32_t loop_index) {
  unsigned char rec[kPublishLogRecordBytes];
  putLittleEndian(topic_id, rec);
  putLittleEndian(stamp_ns, rec + 4);
  putLittleEndian(sample_ns, rec + 12);
  putLittleEndian(publish_wall_ns, rec + 20);
  putLittleEndian(pixel_ns < 0 ? sample_ns : pixel_ns, rec + 28);
  putLittleEndian(loop_index, rec + 36);
  std::lock_guard<std::mutex> lock(mutex_);
  std::fwrite(rec, 1, sizeof(rec), file_);
}

void PublishLogWriter::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::fflush(file_);
}

}  // namespace sim
}  // namespace surgsync
