// Deflate blocks of filtered PNG rows without a match search: every byte is a literal, except
// runs of zero bytes (>= 8, found 8 bytes at a time within a row), which become matches at
// distance 1. One dynamic-Huffman block per band of rows, or stored blocks when those are smaller.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "bit_writer.h"
#include "huffman.h"

namespace surgsync {
namespace png {
namespace detail {

// Below deflate's limit of 15 so that four literals (two table entries of two) always fit in one
// 56-bit put().
constexpr int kMaxLitLenBits = 14;

class BandCoder {
 public:
  // Counts the symbols of `rows` rows of row_bytes bytes (filter-type byte + filtered pixels),
  // or of every row_step-th row of them (an estimate, several times cheaper).
  void count(const uint8_t* data, size_t rows, size_t row_bytes, size_t row_step = 1);
  // After count() on the same data: writes it as one block, dynamic or stored, whichever is
  // smaller (by the estimate when count() sampled). Returns true when it wrote a dynamic block.
  bool write(BitWriter* writer, bool final_block, const uint8_t* data, size_t rows,
             size_t row_bytes);

  struct Counts {
    uint32_t literal[4][256];  // four sub-tables: no store-forwarding stall on repeated bytes
    uint32_t length_symbol[29];  // symbols 257-285
    uint64_t extra_bits;         // of all the lengths
    uint64_t matches;
  };

 private:
  Counts counts_;
  size_t rows_ = 0, counted_rows_ = 0;
  std::vector<uint64_t> pairs_;  // codes of two literals: 512 KiB, reused
};

// Stored blocks (BTYPE 00) of at most 65535 bytes each; the last one final when final_block.
void writeStoredBlocks(BitWriter* writer, bool final_block, const uint8_t* data, size_t n);
// Upper bound of the bits writeStoredBlocks emits for n bytes.
uint64_t storedBlockBits(size_t n);

}  // namespace detail
}  // namespace png
}  // namespace surgsync
