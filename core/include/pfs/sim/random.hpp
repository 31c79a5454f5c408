// The simulator's random numbers. std::mt19937_64 is specified bit for bit by the standard, but
// the std::*_distribution classes are not (libstdc++ and libc++ draw different values), so the
// transforms from raw 64-bit words to uniform, normal and Poisson variates are written here: the
// same seed gives the same streams with any standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace pfs::sim {

/// One random stream. Thread-compatible (one owner at a time).
class SimRandom {
 public:
  explicit SimRandom(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1): the top 53 bits of one engine word.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  /// Standard normal by Marsaglia's polar method (keeps the second variate of each pair).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0, v = 0.0, s = 0.0;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

  bool bernoulli(double p) { return uniform() < p; }

  /// Poisson variate: Knuth's product method for small means, a rounded normal above 30
  /// (clutter counts never need the exact tail).
  int poisson(double mean) {
    if (!(mean > 0.0)) return 0;
    if (mean > 30.0) {
      const double x = std::round(normal(mean, std::sqrt(mean)));
      return x < 0.0 ? 0 : static_cast<int>(x);
    }
    const double limit = std::exp(-mean);
    int k = 0;
    double p = uniform();
    while (p > limit) {
      ++k;
      p *= uniform();
    }
    return k;
  }

  /// A seed for sub-stream `stream` of `seed` (SplitMix64 finaliser), so every sensor gets an
  /// independent stream and adding one sensor does not change the draws of the others.
  static std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace pfs::sim
