// Crash-safe file output shared by the recorders.
#pragma once

#include <cstddef>
#include <string>

namespace surgsync {
namespace recorder {

// Writes `content` to `path` through `.<name>.tmp` beside it + rename, so that `path` is either absent or
// complete. Returns false with a reason on failure.
// No fsync (it would dominate the cost per frame): the rename makes a crash leave either
// nothing or the whole file, not a partial one. A failed write removes its temp file.
bool writeFileAtomic(const std::string& path, const std::string& content, std::string* error);
bool writeFileAtomic(const std::string& path, const void* data, size_t size, std::string* error);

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
