// Crash-tolerant JSON list writer: entries are appended as JSON lines and flushed one by one, so a
// kill -9 loses at most a partial last line; finalize() rewrites the file as the JSON list the
// documented format uses (temporary file + fsync + rename). Readers accept both forms.
#pragma once

#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

namespace surgsync {
namespace offline {

class JsonLinesWriter {
 public:
  explicit JsonLinesWriter(const std::string& path);  // throws std::runtime_error
  ~JsonLinesWriter();
  JsonLinesWriter(const JsonLinesWriter&) = delete;
  JsonLinesWriter& operator=(const JsonLinesWriter&) = delete;

  void append(const nlohmann::json& entry);
  // Closes the lines file and replaces it by the JSON list of all entries; idempotent.
  void finalize();
  uint64_t entryCount() const;

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  uint64_t entries_ = 0;
  mutable std::mutex mutex_;
};

}  // namespace offline
}  // namespace surgsync
