#include "huffman.h"

#include <algorithm>
#include <vector>

namespace surgsync {
namespace png {
namespace detail {
namespace {

// Order in which the code-length code lengths are sent (RFC 1951 3.2.7).
constexpr uint8_t kCodeLengthOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5,
                                          11, 4, 12, 3, 13, 2, 14, 1, 15};
constexpr uint8_t kCodeLengthExtraBits[19] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                              0, 0, 0, 0, 0, 0, 2, 3, 7};

uint16_t reverseBits(uint16_t code, int len) {
  uint16_t out = 0;
  for (int i = 0; i < len; ++i) {
    out = static_cast<uint16_t>((out << 1) | (code & 1));
    code >>= 1;
  }
  return out;
}

}  // namespace

void buildLengthLimitedLengths(const uint32_t* freq, int n, int max_bits, uint8_t* lengths) {
  std::fill(lengths, lengths + n, 0);
  // Used symbols, lightest first (ties by symbol, so the result is deterministic).
  std::vector<std::pair<uint64_t, int>> leaves;
  for (int s = 0; s < n; ++s) {
    if (freq[s] > 0) leaves.push_back({freq[s], s});
  }
  if (leaves.size() < 2) {  // a one-symbol code would be incomplete: add a second symbol
    for (int s = 0; s < n && leaves.size() < 2; ++s) {
      if (freq[s] == 0) leaves.push_back({0, s});
    }
    for (const auto& leaf : leaves) lengths[leaf.second] = 1;
    return;
  }
  std::sort(leaves.begin(), leaves.end());
  const size_t m = leaves.size();

  // Package-merge (Larmore & Hirschberg): the list of level 1 is the leaves; the list of level
  // j merges the leaves with the packages (pairs of consecutive items) of level j - 1. Taking
  // the first 2m - 2 items of the list of level max_bits, each leaf's code length is the number
  // of levels in which it is chosen. Per level we keep only which items are leaves. A list
  // never holds more than 2m - 1 items.
  // Branch-free merge (the choice is unpredictable): exhausted inputs read as sentinels.
  const size_t width = 2 * m + 2;
  constexpr uint64_t kNoLeaf = ~uint64_t{0};
  constexpr uint64_t kNoPackageHalf = uint64_t{1} << 62;  // pair sum 2^63: above any leaf
  std::vector<uint8_t> is_leaf(static_cast<size_t>(max_bits) * width);
  std::vector<uint64_t> weights(3 * width);
  uint64_t* leaf_weight = weights.data();
  uint64_t* previous = weights.data() + width;
  uint64_t* current = weights.data() + 2 * width;
  for (size_t i = 0; i < m; ++i) {
    leaf_weight[i] = previous[i] = leaves[i].first;
    is_leaf[i] = 1;
  }
  leaf_weight[m] = kNoLeaf;
  size_t previous_size = m;
  for (int level = 1; level < max_bits; ++level) {
    uint8_t* flags = is_leaf.data() + static_cast<size_t>(level) * width;
    const size_t packages = previous_size / 2;
    previous[2 * packages] = previous[2 * packages + 1] = kNoPackageHalf;
    size_t leaf = 0, package = 0;
    const size_t size = m + packages;
    for (size_t i = 0; i < size; ++i) {
      const uint64_t lw = leaf_weight[leaf];
      const uint64_t pw = previous[2 * package] + previous[2 * package + 1];
      const bool take_leaf = lw <= pw;
      current[i] = take_leaf ? lw : pw;
      flags[i] = take_leaf ? 1 : 0;
      leaf += take_leaf ? 1 : 0;
      package += take_leaf ? 0 : 1;
    }
    std::swap(previous, current);
    previous_size = size;
  }
  size_t take = 2 * m - 2;
  for (int level = max_bits - 1; level >= 0 && take > 0; --level) {
    const uint8_t* flags = is_leaf.data() + static_cast<size_t>(level) * width;
    size_t chosen_leaves = 0;
    for (size_t i = 0; i < take; ++i) chosen_leaves += flags[i];
    for (size_t i = 0; i < chosen_leaves; ++i) ++lengths[leaves[i].second];
    take = 2 * (take - chosen_leaves);
  }
}

void buildCanonicalCodes(const uint8_t* lengths, int n, uint16_t* codes) {
  int count[16] = {};
  for (int s = 0; s < n; ++s) ++count[lengths[s]];
  count[0] = 0;
  uint16_t next[16] = {};
  uint16_t code = 0;
  for (int len = 1; len < 16; ++len) {
    code = static_cast<uint16_t>((code + count[len - 1]) << 1);
    next[len] = code;
  }
  for (int s = 0; s < n; ++s) {
    const int len = lengths[s];
    codes[s] = len == 0 ? 0 : reverseBits(next[len]++, len);
  }
}

DynamicHeader::DynamicHeader(const uint8_t litlen_lengths[kLitLenSymbols],
                             const uint8_t dist_lengths[kDistSymbols]) {
  hlit_ = kLitLenSymbols;
  while (hlit_ > 257 && litlen_lengths[hlit_ - 1] == 0) --hlit_;
  hdist_ = kDistSymbols;
  while (hdist_ > 1 && dist_lengths[hdist_ - 1] == 0) --hdist_;
  // All code lengths in one sequence, run-length coded with symbols 16-18.
  uint8_t sequence[kLitLenSymbols + kDistSymbols];
  std::copy(litlen_lengths, litlen_lengths + hlit_, sequence);
  std::copy(dist_lengths, dist_lengths + hdist_, sequence + hlit_);
  const int total = hlit_ + hdist_;
  uint32_t freq[kCodeLengthSymbols] = {};
  auto add = [&](int symbol, int extra) {
    tokens_[token_count_++] = {static_cast<uint8_t>(symbol), static_cast<uint8_t>(extra)};
    ++freq[symbol];
  };
  for (int i = 0; i < total;) {
    const uint8_t value = sequence[i];
    int run = 1;
    while (i + run < total && sequence[i + run] == value) ++run;
    i += run;
    if (value == 0) {
      while (run >= 11) {
        const int r = std::min(run, 138);
        add(18, r - 11);
        run -= r;
      }
      if (run >= 3) {
        add(17, run - 3);
        run = 0;
      }
    } else {
      add(value, 0);
      --run;
      while (run >= 3) {
        const int r = std::min(run, 6);
        add(16, r - 3);
        run -= r;
      }
    }
    for (; run > 0; --run) add(value, 0);
  }
  buildLengthLimitedLengths(freq, kCodeLengthSymbols, 7, cl_lengths_);
  buildCanonicalCodes(cl_lengths_, kCodeLengthSymbols, cl_codes_);
  hclen_ = kCodeLengthSymbols;
  while (hclen_ > 4 && cl_lengths_[kCodeLengthOrder[hclen_ - 1]] == 0) --hclen_;
  bits_ = 3 + 5 + 5 + 4 + 3 * static_cast<uint64_t>(hclen_);
  for (int t = 0; t < token_count_; ++t) {
    bits_ += cl_lengths_[tokens_[t].symbol] + kCodeLengthExtraBits[tokens_[t].symbol];
  }
}

void DynamicHeader::write(BitWriter* writer, bool final_block) const {
  writer->put(final_block ? 1 : 0, 1);
  writer->put(2, 2);  // BTYPE 10: dynamic Huffman codes
  writer->put(static_cast<uint64_t>(hlit_ - 257), 5);
  writer->put(static_cast<uint64_t>(hdist_ - 1), 5);
  writer->put(static_cast<uint64_t>(hclen_ - 4), 4);
  writer->flush();
  for (int i = 0; i < hclen_; ++i) {
    writer->put(cl_lengths_[kCodeLengthOrder[i]], 3);
    writer->flush();
  }
  for (int t = 0; t < token_count_; ++t) {
    const Token& token = tokens_[t];
    writer->put(cl_codes_[token.symbol], cl_lengths_[token.symbol]);
    writer->put(token.extra, kCodeLengthExtraBits[token.symbol]);
    writer->flush();
  }
}

}  // namespace detail
}  // namespace png
}  // namespace surgsync
