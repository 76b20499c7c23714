#include "surgsync/offline/json_lines_writer.h"

#include "surgsync/recorder/file_io.h"

#include <cerrno>
#include <cstring>
#include <fstream>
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
  std::string error;
  if (!recorder::writeFileDurable(path_, list, &error)) throw std::runtime_error(error);
}

uint64_t JsonLinesWriter::entryCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_;
}

}  // namespace offline
}  // namespace surgsync
