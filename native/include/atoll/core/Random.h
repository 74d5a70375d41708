#pragma once
/// @file Random.h
/// @brief Counter-based random numbers: a value is a pure function of (seed, stream, counter),
/// so parallel loops draw the same numbers whatever the thread count or scheduling.
#include <cstdint>

namespace Atoll {

/// @brief SplitMix64 finaliser: a strong 64-bit mix.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// @brief A random stream identified by (seed, a, b); draws are numbered by an internal counter.
class RandomStream {
 public:
  constexpr RandomStream(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0)
      : key_(mix64(seed ^ mix64(a ^ mix64(b + 0x632be59bd9b4e019ULL)))) {}
  /// @brief Next 64 random bits.
  constexpr std::uint64_t next() { return mix64(key_ + 0x9e3779b97f4a7c15ULL * ++counter_); }
  /// @brief Uniform double in [0, 1).
  constexpr double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// @brief Uniform double in [lo, hi).
  constexpr double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

}  // namespace Atoll
