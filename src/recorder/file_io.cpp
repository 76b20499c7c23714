#include "surgsync/recorder/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace fs = std::filesystem;

namespace surgsync {
namespace recorder {

WrittenFiles::~WrittenFiles() {
  for (int fd : pending_) drop(fd);
}

void WrittenFiles::add(int fd) {
  ::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);  // start writeback, do not wait
  pending_.push_back(fd);
  while (pending_.size() > lag_) {
    drop(pending_.front());
    pending_.pop_front();
  }
}

void WrittenFiles::drop(int fd) {
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);  // clean pages go; dirty ones simply stay
  ::close(fd);
}

namespace {

bool writeThroughTemporary(const std::string& path, const void* data, size_t size, std::string* error,
                           WrittenFiles* written, bool durable) {
  // Hidden ".<name>.tmp" beside the target: readers and the clip validator skip (and flag) it.
  const fs::path target(path);
  const std::string tmp =
      (target.parent_path() / ("." + target.filename().string() + ".tmp")).string();
  // POSIX calls, not a stream: every error (a full disk included, which a buffered stream reports
  // only when it is closed) comes back with its errno.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = "cannot open " + tmp + ": " + std::strerror(errno);
    return false;
  }
  const char* next = static_cast<const char*>(data);
  size_t left = size;
  int write_errno = 0;
  while (left > 0) {
    const ssize_t n = ::write(fd, next, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      write_errno = n < 0 ? errno : EIO;
      break;
    }
    next += n;
    left -= static_cast<size_t>(n);
  }
  // A copy of the descriptor outlives the checked close, for WrittenFiles' later drop.
  if (written && write_errno == 0) {
    const int kept = ::dup(fd);
    if (kept >= 0) written->add(kept);
  }
  if (durable && write_errno == 0 && ::fsync(fd) != 0) write_errno = errno;
  if (::close(fd) != 0 && write_errno == 0) write_errno = errno;
  if (write_errno != 0) {
    *error = "cannot write " + tmp + ": " + std::strerror(write_errno);
    ::unlink(tmp.c_str());
    return false;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    *error = "cannot rename " + tmp + ": " + ec.message();
    return false;
  }
  return true;
}

}  // namespace

bool writeFileAtomic(const std::string& path, const std::string& content, std::string* error) {
  return writeThroughTemporary(path, content.data(), content.size(), error, nullptr, false);
}

bool writeFileAtomic(const std::string& path, const void* data, size_t size, std::string* error,
                     WrittenFiles* written) {
  return writeThroughTemporary(path, data, size, error, written, false);
}

bool writeFileDurable(const std::string& path, const std::string& content, std::string* error) {
  return writeThroughTemporary(path, content.data(), content.size(), error, nullptr, true);
}

bool isDiskFullError(const std::string& error) {
  return error.find(std::strerror(ENOSPC)) != std::string::npos ||
         error.find(std::strerror(EDQUOT)) != std::string::npos;
}

std::string createNextIndexedDir(const std::string& parent, std::string* error) {
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    *error = "cannot create " + parent + ": " + ec.message();
    return "";
  }
  // Start after the highest existing index, so that a deleted clip's number is never reused.
  int first = 0;
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.empty() && name.find_first_not_of("0123456789") == std::string::npos &&
        name.size() < 10) {
      first = std::max(first, std::stoi(name) + 1);
    }
  }
  for (int index = first; index < first + 1000000; ++index) {
    const fs::path candidate = fs::path(parent) / std::to_string(index);
    // create_directory is atomic: two recorders never get the same index.
    if (fs::create_directory(candidate, ec)) return candidate.string();
    if (ec) {
      *error = "cannot create " + candidate.string() + ": " + ec.message();
      return "";
    }
  }
  *error = "no free clip index under " + parent;
  return "";
}

int copyFilesWithSuffix(const std::string& from_dir, const std::string& to_dir,
                        const std::string& suffix, std::string* error) {
  std::error_code ec;
  int copied = 0;
  for (const auto& entry : fs::directory_iterator(from_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || name.size() < suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    fs::copy_file(entry.path(), fs::path(to_dir) / name, fs::copy_options::overwrite_existing, ec);
    if (ec) {
      *error = "cannot copy " + entry.path().string() + ": " + ec.message();
      return -1;
    }
    ++copied;
  }
  if (ec) {
    *error = "cannot list " + from_dir + ": " + ec.message();
    return -1;
  }
  return copied;
}

}  // namespace recorder
}  // namespace surgsync
