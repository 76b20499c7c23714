// write(2) until everything is written: the raw logger's files bypass user-space buffering where
// crash safety needs it (data handed to the kernel survives kill -9 of the process).
#pragma once

#include <cstddef>
#include <string>

namespace surgsync {
namespace offline {

// Throws std::runtime_error naming `path` on failure; retries on EINTR and short writes.
void writeAllOrThrow(int fd, const void* data, size_t size, const std::string& path);

}  // namespace offline
}  // namespace surgsync
