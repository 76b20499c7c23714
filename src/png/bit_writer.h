// LSB-first bit output for deflate (RFC 1951 section 3.1.1) through a 64-bit buffer: put() adds
// up to 56 bits after a flush(), flush() stores 8 bytes and keeps the < 8 bits not yet whole.
// The destination needs 8 bytes of slack past the last byte written.
#pragma once

#include <cstdint>
#include <cstring>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "surgsync_png writes 64-bit words in little-endian order"
#endif

namespace surgsync {
namespace png {
namespace detail {

class BitWriter {
 public:
  explicit BitWriter(uint8_t* out) : out_(out) {}

  // code must have no bits set at or above len; after flush(), len totals up to 56 are safe.
  void put(uint64_t code, unsigned len) {
    bits_ |= code << count_;
    count_ += len;
  }
  void flush() {
    std::memcpy(out_, &bits_, sizeof(bits_));
    out_ += count_ >> 3;
    bits_ >>= count_ & ~7u;  // count_ <= 63 here
    count_ &= 7;
  }
  // Pads with zero bits to a byte boundary and flushes.
  void alignToByte() {
    flush();
    if (count_ != 0) {
      count_ = 8;
      flush();
    }
  }
  // Raw bytes after alignToByte().
  void putBytes(const uint8_t* data, size_t n) {
    std::memcpy(out_, data, n);
    out_ += n;
  }
  uint8_t* position() const { return out_; }  // valid after alignToByte()

 private:
  uint8_t* out_;
  uint64_t bits_ = 0;
  unsigned count_ = 0;
};

}  // namespace detail
}  // namespace png
}  // namespace surgsync
