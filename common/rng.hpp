#pragma once
// Deterministic random numbers for disturbances and sensor noise.
//
// std::normal_distribution is implementation-defined, so its sequence may change with the standard
// library; the plant must give the same numbers bit for bit for a config and seed, offline or in
// the real-time process. xoshiro256** (Blackman & Vigna 2018) seeded through splitmix64, and the
// polar Box-Muller method (Marsaglia 1964), are fixed algorithms that we own. No allocation, no
// locks.
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace hddservo {

class Rng {
 public:
  explicit Rng(uint64_t seed = 1) { reseed(seed); }

  void reseed(uint64_t seed) {
    uint64_t z = seed;
    for (auto& s : state_) s = splitmix64(z);
    has_spare_ = false;
  }

  uint64_t next_u64() {
    const uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform on [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

  // Standard normal N(0, 1), polar Box-Muller; the second variate of each pair is kept.
  double gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return u * m;
  }

  // The next n values of gaussian(), bit for bit, written to out[0], out[stride], ..., out[(n - 1)
  // stride], leaving the generator (spare included) where n calls of gaussian() leave it. For
  // blocks of noise drawn ahead of a simulation (common/rng.cpp): the same polar method, rearranged
  // so that the candidates are drawn without branches and the log, division and square root run
  // over a block at a time (the division and the square root vectorised: IEEE operations, correctly
  // rounded, so the same bits as the scalar ones).
  void fill_gaussian(double* out, size_t n, size_t stride = 1);

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t splitmix64(uint64_t& z) {
    uint64_t r = (z += 0x9e3779b97f4a7c15ULL);
    r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
    return r ^ (r >> 31);
  }
  uint64_t state_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace hddservo
