#include "surgsync/offline/posix_file.h"
#include "surgsync/recorder/file_io.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace surgsync {
namespace offline {

void writeAllOrThrow(int fd, const void* data, size_t size, const std::string& path) {
  const char* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t written = ::write(fd, bytes, size);
    if (written < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
    }
    bytes += written;
    size -= static_cast<size_t>(written);
  }
}

std::string writeFailureStopReason(const std::string& error) {
  return (recorder::isDiskFullError(error) ? "disk full: " : "write failed: ") + error;
}

}  // namespace offline
}  // namespace surgsync
