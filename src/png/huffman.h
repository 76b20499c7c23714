// Length-limited Huffman codes and the dynamic-block header of deflate (RFC 1951 3.2.2, 3.2.7).
#pragma once

#include <cstdint>

#include "bit_writer.h"

namespace surgsync {
namespace png {
namespace detail {

constexpr int kLitLenSymbols = 286;  // 0-255 literals, 256 end of block, 257-285 lengths
constexpr int kDistSymbols = 30;
constexpr int kEndOfBlock = 256;

// Optimal code lengths, each <= max_bits, for the symbols with freq > 0 (package-merge), other
// symbols get 0. The code is always complete: when fewer than two symbols are used, the lowest
// unused ones get length 1 too, as inflaters (zlib) reject an incomplete code.
// Needs n <= 2^max_bits and n >= 2.
void buildLengthLimitedLengths(const uint32_t* freq, int n, int max_bits, uint8_t* lengths);

// Canonical codes of the lengths (RFC 1951 3.2.2), bit-reversed for LSB-first output.
void buildCanonicalCodes(const uint8_t* lengths, int n, uint16_t* codes);

// The header of a dynamic-Huffman block for these lit/len and distance code lengths.
class DynamicHeader {
 public:
  DynamicHeader(const uint8_t litlen_lengths[kLitLenSymbols],
                const uint8_t dist_lengths[kDistSymbols]);
  // Size in bits of what write() emits.
  uint64_t bits() const { return bits_; }
  void write(BitWriter* writer, bool final_block) const;

 private:
  static constexpr int kCodeLengthSymbols = 19;
  struct Token {
    uint8_t symbol;  // 0-15 a length, 16 repeat, 17/18 zero runs
    uint8_t extra;   // value of the extra bits
  };
  int hlit_ = 0, hdist_ = 0, hclen_ = 0;
  Token tokens_[kLitLenSymbols + kDistSymbols] = {};
  int token_count_ = 0;
  uint8_t cl_lengths_[kCodeLengthSymbols] = {};
  uint16_t cl_codes_[kCodeLengthSymbols] = {};
  uint64_t bits_ = 0;
};

}  // namespace detail
}  // namespace png
}  // namespace surgsync
