// A reusable output buffer that is never zero-filled: an encoder writes straight into it (a
// std::vector would value-initialize MBs on every resize, or cost a copy from a scratch buffer).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

namespace surgsync {
namespace recorder {

class ByteBuffer {
 public:
  // Room for at least `bytes`; the contents are kept only when no new storage is needed.
  uint8_t* reserve(size_t bytes) {
    if (bytes > capacity_) {
      storage_.reset(new uint8_t[bytes]);  // default-initialized: not zeroed
      capacity_ = bytes;
      size_ = 0;
    }
    return storage_.get();
  }
  // The number of valid bytes (at most the reserved size).
  void setSize(size_t bytes) { size_ = bytes; }
  uint8_t* data() { return storage_.get(); }
  const uint8_t* data() const { return storage_.get(); }
  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }

 private:
  std::unique_ptr<uint8_t[]> storage_;
  size_t capacity_ = 0;
  size_t size_ = 0;
};

}  // namespace recorder
}  // namespace surgsync
