// The bulk Gaussian draw (Rng::fill_gaussian) against the call-by-call polar method it rearranges:
// the same numbers bit for bit, at any stride, for odd and even counts (the spare carried across),
// and the generator left in the same state.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/rng.hpp"

namespace hddservo {
namespace {

TEST(Rng, FillGaussianEqualsGaussianCallByCall) {
  Rng by_call(12345), by_block(12345);
  // Uneven counts: odd ones leave a spare, 700 crosses fill_gaussian's internal block of 256 pairs.
  for (size_t n : {size_t{0}, size_t{1}, size_t{2}, size_t{5}, size_t{700}, size_t{513}, size_t{1},
                   size_t{64}}) {
    for (size_t stride : {size_t{1}, size_t{3}}) {
      std::vector<double> expected(n), got(n * stride, -7.0);
      for (double& v : expected) v = by_call.gaussian();
      by_block.fill_gaussian(got.data(), n, stride);
      for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(got[i * stride], expected[i]) << "n " << n << " stride " << stride << " at " << i;
      for (size_t i = 0; i < got.size(); ++i) {
        if (i % stride != 0) {
          ASSERT_EQ(got[i], -7.0) << "wrote between strides at " << i;
        }
      }
      ASSERT_EQ(by_call.gaussian(), by_block.gaussian()) << "state after n " << n;
      ASSERT_EQ(by_call.next_u64(), by_block.next_u64());
    }
  }
}

TEST(Rng, FillGaussianHasUnitVariance) {
  // An independent check that the values are standard normal (not only equal to gaussian()): the
  // sample mean and variance of 200,000 draws within 5 standard errors of 0 and 1.
  Rng rng(99);
  std::vector<double> x(200000);
  rng.fill_gaussian(x.data(), x.size());
  double sum = 0.0, sq = 0.0;
  for (double v : x) sum += v, sq += v * v;
  const double n = static_cast<double>(x.size()), mean = sum / n, var = sq / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
}

}  // namespace
}  // namespace hddservo
