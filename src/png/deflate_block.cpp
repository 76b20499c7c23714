#include "deflate_block.h"

#include <cstring>

namespace surgsync {
namespace png {
namespace detail {
namespace {

constexpr size_t kMaxStoredBlock = 65535;
constexpr int kMinMatch = 3;
constexpr int kMaxMatch = 258;

// Match length -> lit/len symbol, extra-bit count and value (RFC 1951 3.2.5).
struct LengthCode {
  uint16_t symbol;
  uint8_t extra_bits;
  uint8_t extra_value;
};

struct LengthTable {
  LengthCode code[kMaxMatch + 1];
  LengthTable() {
    // First length of symbols 257..284 and their extra bits; 285 is 258 alone.
    static constexpr uint16_t kBase[28] = {3,  4,  5,  6,  7,  8,  9,  10,  11,  13,
                                           15, 17, 19, 23, 27, 31, 35, 43,  51,  59,
                                           67, 83, 99, 115, 131, 163, 195, 227};
    static constexpr uint8_t kExtra[28] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2,
                                           2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5};
    std::memset(code, 0, sizeof(code));
    for (int s = 0; s < 28; ++s) {
      for (int v = 0; v < (1 << kExtra[s]) && kBase[s] + v < kMaxMatch; ++v) {
        code[kBase[s] + v] = {static_cast<uint16_t>(257 + s), kExtra[s], static_cast<uint8_t>(v)};
      }
    }
    code[kMaxMatch] = {285, 0, 0};
  }
};

const LengthTable& lengthTable() {
  static const LengthTable table;
  return table;
}

uint64_t load64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

// A run of `len` zero bytes: a literal zero unless the byte before is one, then matches at
// distance 1 (never leaving 1-2 bytes that no match can cover), then literal zeros.
template <class Sink>
void zeroRun(Sink& sink, size_t len, bool after_zero) {
  if (!after_zero) {
    sink.literal(0);
    --len;
  }
  while (len >= static_cast<size_t>(kMinMatch)) {
    size_t m = len;
    if (m > static_cast<size_t>(kMaxMatch)) {
      m = len - kMaxMatch < static_cast<size_t>(kMinMatch) ? len - kMinMatch : kMaxMatch;
    }
    sink.match(static_cast<int>(m));
    len -= m;
  }
  for (; len > 0; --len) sink.literal(0);
}

// The one segmentation both passes share: the filter byte, then 8-byte words of literals, and
// zero runs starting at an all-zero word.
template <class Sink>
void scanRows(const uint8_t* data, size_t rows, size_t row_bytes, Sink& sink) {
  const size_t n = row_bytes - 1;
  for (size_t r = 0; r < rows; ++r) {
    const uint8_t* row = data + r * row_bytes;
    sink.literal(row[0]);
    const uint8_t* px = row + 1;
    size_t i = 0;
    while (i + 8 <= n) {
      const uint64_t w = load64(px + i);
      if (w != 0) {
        sink.literals8(w);
        i += 8;
        continue;
      }
      size_t j = i + 8;
      while (j + 8 <= n && load64(px + j) == 0) j += 8;
      while (j < n && px[j] == 0) ++j;
      zeroRun(sink, j - i, i > 0 && px[i - 1] == 0);
      i = j;
    }
    for (; i < n; ++i) sink.literal(px[i]);
  }
}

class Counter {
 public:
  explicit Counter(BandCoder::Counts* counts) : c_(counts) { std::memset(c_, 0, sizeof(*c_)); }
  void literal(uint8_t b) { ++c_->literal[0][b]; }
  void literals8(uint64_t w) {
    ++c_->literal[0][w & 0xff];
    ++c_->literal[1][(w >> 8) & 0xff];
    ++c_->literal[2][(w >> 16) & 0xff];
    ++c_->literal[3][(w >> 24) & 0xff];
    ++c_->literal[0][(w >> 32) & 0xff];
    ++c_->literal[1][(w >> 40) & 0xff];
    ++c_->literal[2][(w >> 48) & 0xff];
    ++c_->literal[3][w >> 56];
  }
  void match(int length) {
    const LengthCode& code = lengthTable().code[length];
    ++c_->length_symbol[code.symbol - 257];
    c_->extra_bits += code.extra_bits;
    ++c_->matches;
  }

 private:
  BandCoder::Counts* c_;
};

// Holds the bit writer by value, so that its state stays in registers (through a pointer the
// compiler must assume that the byte stores may change it).
class Emitter {
 public:
  // single[s] = code | length << 32 for every lit/len symbol s; pairs[b1 << 8 | b0] the same
  // for the literal b0 followed by b1.
  Emitter(const BitWriter& writer, const uint64_t* single, const uint64_t* pairs,
          uint64_t distance1_code, unsigned distance_bits)
      : writer_(writer), single_(single), pairs_(pairs), dist_code_(distance1_code),
        dist_bits_(distance_bits) {}
  const BitWriter& writer() const { return writer_; }
  void literal(uint8_t b) { symbol(b); }
  void literals8(uint64_t w) {
    put4(static_cast<uint32_t>(w));
    put4(static_cast<uint32_t>(w >> 32));
  }
  void match(int length) {
    const LengthCode& code = lengthTable().code[length];
    const uint64_t e = single_[code.symbol];
    writer_.put(static_cast<uint32_t>(e), static_cast<unsigned>(e >> 32));
    writer_.put(code.extra_value, code.extra_bits);
    writer_.put(dist_code_, dist_bits_);
    writer_.flush();
  }
  void symbol(int s) {
    const uint64_t e = single_[s];
    writer_.put(static_cast<uint32_t>(e), static_cast<unsigned>(e >> 32));
    writer_.flush();
  }

 private:
  // Four literals (<= 4 x 14 bits) from two pair entries: one put, one flush.
  void put4(uint32_t v) {
    const uint64_t e01 = pairs_[v & 0xffff], e23 = pairs_[v >> 16];
    const unsigned l01 = static_cast<unsigned>(e01 >> 32);
    const uint64_t code23 = static_cast<uint32_t>(e23);
    writer_.put(static_cast<uint32_t>(e01) | code23 << l01, l01 + static_cast<unsigned>(e23 >> 32));
    writer_.flush();
  }

  BitWriter writer_;
  const uint64_t* single_;
  const uint64_t* pairs_;
  uint64_t dist_code_;
  unsigned dist_bits_;
};

// pairs[b1 << 8 | b0] = the codes of literal b0 then b1, and their total length << 32. Cloned
// for AVX2 (variable 64-bit shifts vectorize), as this runs once per band over 512 KiB.
#if defined(__x86_64__)
__attribute__((target_clones("avx2", "default")))
#endif
void buildPairTable(const uint64_t* single, uint64_t* pairs) {
  uint64_t code[256], len[256];
  for (int b = 0; b < 256; ++b) {
    code[b] = static_cast<uint32_t>(single[b]);
    len[b] = single[b] >> 32;
  }
  for (int b1 = 0; b1 < 256; ++b1) {
    const uint64_t code1 = code[b1], len1 = len[b1];
    uint64_t* row = pairs + (b1 << 8);
    for (int b0 = 0; b0 < 256; ++b0) {
      row[b0] = (code[b0] | code1 << len[b0]) | (len[b0] + len1) << 32;
    }
  }
}

}  // namespace

void BandCoder::count(const uint8_t* data, size_t rows, size_t row_bytes, size_t row_step) {
  Counter counter(&counts_);
  if (row_step <= 1) {
    scanRows(data, rows, row_bytes, counter);
    rows_ = counted_rows_ = rows;
    return;
  }
  counted_rows_ = 0;
  for (size_t r = 0; r < rows; r += row_step, ++counted_rows_) {
    scanRows(data + r * row_bytes, 1, row_bytes, counter);
  }
  rows_ = rows;
}

bool BandCoder::write(BitWriter* writer, bool final_block, const uint8_t* data, size_t rows,
                      size_t row_bytes) {
  // Counts of a sample of the rows are scaled up, and every symbol gets one more, since rows
  // not counted may hold any.
  const bool sampled = counted_rows_ < rows_;
  auto scaled = [&](uint64_t count) {
    return sampled ? count * rows_ / counted_rows_ + 1 : count;
  };
  uint32_t freq[kLitLenSymbols] = {};
  for (int b = 0; b < 256; ++b) {
    freq[b] = static_cast<uint32_t>(scaled(counts_.literal[0][b] + counts_.literal[1][b] +
                                           counts_.literal[2][b] + counts_.literal[3][b]));
  }
  freq[kEndOfBlock] = 1;
  for (int s = 0; s < 29; ++s) {
    freq[257 + s] = static_cast<uint32_t>(scaled(counts_.length_symbol[s]));
  }
  uint8_t litlen_lengths[kLitLenSymbols];
  buildLengthLimitedLengths(freq, kLitLenSymbols, kMaxLitLenBits, litlen_lengths);
  // Distance code: symbols 0 (distance 1, the only one used) and 1, one bit each, so that the
  // code is complete.
  uint8_t dist_lengths[kDistSymbols] = {1, 1};
  uint16_t dist_codes[kDistSymbols];
  buildCanonicalCodes(dist_lengths, kDistSymbols, dist_codes);
  const DynamicHeader header(litlen_lengths, dist_lengths);

  // Exact when every row was counted, else an estimate (the block may then come out a little
  // bigger than stored blocks would be; maxEncodedSize allows for it).
  uint64_t bits =
      header.bits() + scaled(counts_.extra_bits) + scaled(counts_.matches) * dist_lengths[0];
  for (int s = 0; s < kLitLenSymbols; ++s) {
    bits += static_cast<uint64_t>(freq[s]) * litlen_lengths[s];
  }
  const size_t n = rows * row_bytes;
  if (bits >= storedBlockBits(n)) {
    writeStoredBlocks(writer, final_block, data, n);
    return false;
  }
  uint16_t litlen_codes[kLitLenSymbols];
  buildCanonicalCodes(litlen_lengths, kLitLenSymbols, litlen_codes);
  uint64_t single[kLitLenSymbols];
  for (int s = 0; s < kLitLenSymbols; ++s) {
    single[s] = litlen_codes[s] | static_cast<uint64_t>(litlen_lengths[s]) << 32;
  }
  pairs_.resize(1 << 16);
  buildPairTable(single, pairs_.data());
  header.write(writer, final_block);
  Emitter emitter(*writer, single, pairs_.data(), dist_codes[0], dist_lengths[0]);
  scanRows(data, rows, row_bytes, emitter);
  emitter.symbol(kEndOfBlock);
  *writer = emitter.writer();
  return true;
}

uint64_t storedBlockBits(size_t n) {
  const uint64_t blocks = n == 0 ? 1 : (n + kMaxStoredBlock - 1) / kMaxStoredBlock;
  return blocks * (3 + 7 + 32) + 8 * static_cast<uint64_t>(n);
}

void writeStoredBlocks(BitWriter* writer, bool final_block, const uint8_t* data, size_t n) {
  do {
    const size_t len = n < kMaxStoredBlock ? n : kMaxStoredBlock;
    n -= len;
    writer->put(final_block && n == 0 ? 1 : 0, 1);
    writer->put(0, 2);  // BTYPE 00: stored
    writer->alignToByte();
    writer->put(len | (~len & 0xffff) << 16, 32);  // LEN, NLEN
    writer->flush();
    writer->putBytes(data, len);
    data += len;
  } while (n > 0);
}

}  // namespace detail
}  // namespace png
}  // namespace surgsync
