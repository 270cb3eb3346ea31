// Seeded random numbers that give the same sequence on every platform and standard library
// (std:: distributions do not), so the same recipe and seed give the same bytes everywhere.
#pragma once

#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace ngdf {

// SplitMix64: mixes a seed and a stream id into a well-spread 64-bit state.
inline uint64_t MixSeed(uint64_t seed, uint64_t stream = 0) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// xoshiro256** generator with explicit, serialisable state.
class Random {
 public:
  explicit Random(uint64_t seed = 0, uint64_t stream = 0) { Seed(seed, stream); }

  void Seed(uint64_t seed, uint64_t stream = 0) {
    uint64_t x = MixSeed(seed, stream);
    for (auto& s : state_) {
      x = MixSeed(x, 0);
      s = x;
    }
  }

  uint64_t NextU64() {
    const uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); n > 0.
  uint64_t UniformInt(uint64_t n) { return static_cast<uint64_t>(Uniform() * static_cast<double>(n)) % n; }

  // Standard normal by Box-Muller (no cached second value, so the state alone is the state).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

  const uint64_t* state() const { return state_; }
  void set_state(const uint64_t state[4]) {
    for (int i = 0; i < 4; ++i) state_[i] = state[i];
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t state_[4];
};

// 0..n-1 in a uniformly random order (Fisher-Yates), the same for the same generator state.
inline std::vector<int64_t> ShuffledIndices(size_t n, Random& random) {
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), int64_t{0});
  for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[random.UniformInt(i)]);
  return order;
}

}  // namespace ngdf
