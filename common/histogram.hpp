#pragma once
// Fixed-bin latency histogram, preallocated, for the real-time loops (cyclictest's habit).
//
// Bin i counts values in [i * bin_ns, (i + 1) * bin_ns); values at or past n_bins * bin_ns go to
// the overflow count, and the largest value with its sample index is kept exactly, so the one
// outlier that matters is never lost in a bin. record() is a few integer operations: no allocation,
// no lock.
#include <algorithm>
#include <array>
#include <cstdint>

namespace hddservo {

class LatencyHistogram {
 public:
  static constexpr int kBins = 1000;

  explicit LatencyHistogram(int32_t bin_ns = 1000) : bin_ns_(bin_ns) {}

  void record(int64_t value_ns, int64_t seq) noexcept {
    const int64_t v = std::max<int64_t>(value_ns, 0);  // early wake-ups count as zero latency
    const int64_t bin = v / bin_ns_;
    if (bin < kBins)
      ++bins_[static_cast<size_t>(bin)];
    else
      ++overflow_;
    ++count_;
    if (value_ns > max_ || count_ == 1) {
      max_ = value_ns;
      max_seq_ = seq;
    }
  }

  void clear() noexcept {
    bins_.fill(0);
    overflow_ = count_ = 0;
    max_ = 0;
    max_seq_ = -1;
  }

  // The value below which a fraction q of the samples lie, resolved to the upper edge of its bin;
  // a quantile that falls in the overflow is reported as the exact maximum.
  int64_t quantile_ns(double q) const noexcept {
    if (count_ == 0) return 0;
    const auto rank = static_cast<int64_t>(q * static_cast<double>(count_ - 1)) + 1;
    int64_t seen = 0;
    for (int i = 0; i < kBins; ++i) {
      seen += bins_[static_cast<size_t>(i)];
      if (seen >= rank) return std::min<int64_t>(static_cast<int64_t>(i + 1) * bin_ns_, max_);
    }
    return max_;
  }

  int32_t bin_ns() const noexcept { return bin_ns_; }
  const std::array<int64_t, kBins>& bins() const noexcept { return bins_; }
  int64_t overflow() const noexcept { return overflow_; }
  int64_t count() const noexcept { return count_; }
  int64_t max_ns() const noexcept { return max_; }
  int64_t max_seq() const noexcept { return max_seq_; }

  // For rebuilding a histogram received in a message.
  void assign(const int64_t* bins, int n, int64_t overflow, int64_t max_ns,
              int64_t max_seq) noexcept {
    clear();
    for (int i = 0; i < std::min(n, kBins); ++i) {
      bins_[static_cast<size_t>(i)] = bins[i];
      count_ += bins[i];
    }
    overflow_ = overflow;
    count_ += overflow;
    max_ = max_ns;
    max_seq_ = max_seq;
  }

 private:
  int32_t bin_ns_;
  std::array<int64_t, kBins> bins_{};
  int64_t overflow_ = 0;
  int64_t count_ = 0;
  int64_t max_ = 0;
  int64_t max_seq_ = -1;
};

}  // namespace hddservo
