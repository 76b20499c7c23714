#include "surgsync/offline/json_lines_writer.h"

#include "surgsync/offline/posix_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace surgsync {
namespace offline {

JsonLinesWriter::JsonLinesWriter(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
}

JsonLinesWriter::~JsonLinesWriter() {
  try {
    finalize();
  } catch (const std::exception&) {
    // A destructor cannot report; finalize() is called explicitly on every normal path.
  }
}

void JsonLinesWriter::append(const nlohmann::json& entry) {
  const std::string line = entry.dump() + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  if (!file_) return;
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
  }
  ++entries_;
}

void JsonLinesWriter::finalize() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!file_) return;
  std::fclose(file_);
  file_ = nullptr;
  std::ifstream lines(path_);
  std::string line;
  std::string list = "[";
  bool first = true;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    list += first ? "\n" : ",\n";
    list += line;
    first = false;
  }
  list += "\n]\n";
  writeFileAtomically(path_, list);
}

uint64_t JsonLinesWriter::entryCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_;
}

void writeFileAtomically(const std::string& path, const std::string& content) {
  const std::string temporary = path + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + temporary + ": " + std::strerror(errno));
  try {
    writeAllOrThrow(fd, content.data(), content.size(), temporary);
  } catch (const std::exception&) {
    ::close(fd);
    ::unlink(temporary.c_str());  // a full disk: leave the old file, free what the copy took
    throw;
  }
  ::fsync(fd);
  ::close(fd);
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot rename " + temporary + " to " + path + ": " + std::strerror(errno));
  }
}

}  // namespace offline
}  // namespace surgsync
