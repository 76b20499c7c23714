// The one pseudo-random generator of the simulator: splitmix64 (Steele, Lea, Flood 2014).
// Chosen because it is a few lines, has no hidden state beyond one uint64, and the Python mirror
// (src/surgsync/sim/trajectory.py) reproduces it bit for bit.
#pragma once
#include <cstdint>

namespace surgsync {
namespace sim {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform double in [0, 1) from the top 53 bits (exact in both languages).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  // Uniform integer in [lo, hi].
  int64_t uniformInt(int64_t lo, int64_t hi) {
    return lo + static_cast<int64_t>(next() % static_cast<uint64_t>(hi - lo + 1));
  }

 private:
  uint64_t state_;
};

// Stateless hash of (seed, index): the same draw for sample k however the loop got there.
inline uint64_t hashIndex(uint64_t seed, uint64_t index) {
  SplitMix64 rng(seed ^ (index * 0xD1B54A32D192ED03ULL));
  return rng.next();
}

}  // namespace sim
}  // namespace surgsync
