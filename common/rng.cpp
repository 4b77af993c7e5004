#include "common/rng.hpp"

#include <algorithm>

namespace hddservo {
namespace {

// m_j = sqrt(-2 log(s_j) / s_j), the polar method's scale (Marsaglia 1964), from log_s_j =
// log(s_j), for a block. The same IEEE operations in the same order as gaussian() (multiply,
// divide, square root; each correctly rounded, so a vector lane gives the scalar's bits). The
// square root's argument is > 0 (0 < s < 1), so errno is never set and the file is compiled with
// -fno-math-errno to let it vectorise; no FMA can form (no multiply feeds an add). Cloned for AVX2
// (run-time dispatch).
__attribute__((target_clones("avx512f", "avx2", "default"))) void polar_scale(double* m,
                                                                              const double* log_s,
                                                                              const double* s,
                                                                              size_t n) {
  for (size_t j = 0; j < n; ++j) m[j] = std::sqrt(-2.0 * log_s[j] / s[j]);
}

}  // namespace

void Rng::fill_gaussian(double* out, size_t n, size_t stride) {
  size_t i = 0;
  if (n > 0 && has_spare_) {
    out[0] = spare_;
    has_spare_ = false;
    i = 1;
  }
  constexpr size_t kBlock = 256;  // pairs per block (four arrays of 2 KiB: stay in L1)
  alignas(64) double u[kBlock], v[kBlock], s[kBlock], log_s[kBlock], m[kBlock];
  while (i < n) {
    const size_t pairs = std::min(kBlock, (n - i + 1) / 2);
    // Candidates exactly as gaussian() draws them; a rejected one is overwritten by the next (the
    // index advances only on acceptance), so the loop has no data-dependent branch.
    size_t accepted = 0;
    while (accepted < pairs) {
      const double a = 2.0 * uniform() - 1.0;
      const double b = 2.0 * uniform() - 1.0;
      const double q = a * a + b * b;
      u[accepted] = a, v[accepted] = b, s[accepted] = q;
      accepted += static_cast<size_t>((q < 1.0) & (q != 0.0));
    }
    for (size_t j = 0; j < pairs; ++j) log_s[j] = std::log(s[j]);
    polar_scale(m, log_s, s, pairs);
    // Every pair but an odd count's last is written whole; that one's second value is the spare, as
    // gaussian() keeps it.
    const size_t whole = std::min(pairs, (n - i) / 2);
    double* o = out + i * stride;
    for (size_t j = 0; j < whole; ++j)
      o[2 * j * stride] = u[j] * m[j], o[(2 * j + 1) * stride] = v[j] * m[j];
    i += 2 * whole;
    if (whole < pairs) {
      out[i * stride] = u[whole] * m[whole];
      ++i;
      spare_ = v[whole] * m[whole];
      has_spare_ = true;
    }
  }
}

}  // namespace hddservo
