// Crash-safe file output shared by the recorders.
#pragma once

#include <cstddef>
#include <deque>
#include <string>

namespace surgsync {
namespace recorder {

// Writes `content` to `path` through `.<name>.tmp` beside it + rename, so that `path` is either absent or
// complete. Returns false with a reason on failure.
// No fsync (it would dominate the cost per frame): the rename makes a crash leave either
// nothing or the whole file, not a partial one. A failed write removes its temp file.
bool writeFileAtomic(const std::string& path, const std::string& content, std::string* error);

// Frames a recorder writes are never read back by it: keeping them in the page cache only takes
// fresh pages for every file. WrittenFiles starts each file's writeback at once and, `lag` files
// later (by then on disk), drops its pages from the cache, so that the next files reuse them.
// Measured on a 2-core VM (AMD EPYC 2.25 GHz), 2.3 MB PNGs: 1.8-2.8 ms of kernel CPU per file
// written plainly, 0.7-1.1 ms so. One per writer thread.
class WrittenFiles {
 public:
  explicit WrittenFiles(size_t lag = 8) : lag_(lag) {}
  ~WrittenFiles();
  WrittenFiles(const WrittenFiles&) = delete;
  WrittenFiles& operator=(const WrittenFiles&) = delete;
  // Takes a descriptor of a file just written (closes it in its turn).
  void add(int fd);

 private:
  void drop(int fd);
  size_t lag_;
  std::deque<int> pending_;
};

// written: the file's pages leave the page cache a few files later (see WrittenFiles).
bool writeFileAtomic(const std::string& path, const void* data, size_t size, std::string* error,
                     WrittenFiles* written = nullptr);

// As writeFileAtomic, with an fsync before the rename: for a file written once at the end whose
// loss on a power cut would cost the recording (the raw logger's final frame lists), not per frame.
bool writeFileDurable(const std::string& path, const std::string& content, std::string* error);

// Whether a write error message of this file is a full disk or quota (ENOSPC, EDQUOT): nothing
// more can be written there.
bool isDiskFullError(const std::string& error);

// The first decimal name under `parent` that does not exist yet (0, 1, 2, ...), created as a
// directory; an existing clip is never reused. Returns an empty string with a reason on failure.
std::string createNextIndexedDir(const std::string& parent, std::string* error);

// Copies every regular file ending in `suffix` from `from_dir` into `to_dir`. Returns the number
// copied, or -1 with a reason.
int copyFilesWithSuffix(const std::string& from_dir, const std::string& to_dir,
                        const std::string& suffix, std::string* error);

}  // namespace recorder
}  // namespace surgsync
