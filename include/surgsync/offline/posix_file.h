// write(2) until everything is written: the raw logger's files bypass user-space buffering where
// crash safety needs it (data handed to the kernel survives kill -9 of the process).
#pragma once

#include <cstddef>
#include <string>

namespace surgsync {
namespace offline {

// Throws std::runtime_error naming `path` on failure; retries on EINTR and short writes.
void writeAllOrThrow(int fd, const void* data, size_t size, const std::string& path);

// The stop reason of a recording cut short by a write error: "disk full: <error>" when the error
// is a full disk or quota (recorder::isDiskFullError, as the online recorder decides), else
// "write failed: <error>".
std::string writeFailureStopReason(const std::string& error);

}  // namespace offline
}  // namespace surgsync
