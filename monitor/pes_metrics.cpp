#include "monitor/pes_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hddservo::monitor {
namespace {

// First kept sample: the first at t = k T >= drop_s (with a little slack for rounding of drop_s /
// T).
int64_t first_kept(double sample_time_s, double drop_s) {
  if (!(sample_time_s > 0.0)) throw std::invalid_argument("pes_metrics: sample time must be > 0");
  if (!(drop_s >= 0.0)) throw std::invalid_argument("pes_metrics: drop time must be >= 0");
  return static_cast<int64_t>(std::ceil(drop_s / sample_time_s - 1e-9));
}

void check(const std::vector<double>& pes, int64_t start, int sectors) {
  if (sectors < 1) throw std::invalid_argument("pes_metrics: sectors per revolution must be >= 1");
  const int64_t kept = static_cast<int64_t>(pes.size()) - start;
  if (kept < 2 * static_cast<int64_t>(sectors))
    throw std::invalid_argument("pes_metrics: need at least 2 whole revolutions (" +
                                std::to_string(2 * sectors) + " samples) after the drop, got " +
                                std::to_string(std::max<int64_t>(kept, 0)));
}

}  // namespace

std::vector<double> repeatable_pes(const std::vector<double>& pes, double sample_time_s,
                                   int sectors, double drop_s) {
  const int64_t start = first_kept(sample_time_s, drop_s);
  check(pes, start, sectors);
  const int64_t revs = (static_cast<int64_t>(pes.size()) - start) / sectors;
  std::vector<double> rpe(sectors, 0.0);
  for (int64_t r = 0; r < revs; ++r)
    for (int n = 0; n < sectors; ++n) rpe[n] += pes[start + r * sectors + n];
  for (double& v : rpe) v /= static_cast<double>(revs);
  return rpe;
}

PesMetrics pes_metrics(const std::vector<double>& pes, double sample_time_s, int sectors,
                       double drop_s, double track_pitch) {
  if (!(track_pitch > 0.0)) throw std::invalid_argument("pes_metrics: track pitch must be > 0");
  const int64_t start = first_kept(sample_time_s, drop_s);
  const std::vector<double> rpe = repeatable_pes(pes, sample_time_s, sectors, drop_s);
  const int64_t kept = static_cast<int64_t>(pes.size()) - start;
  const int64_t revs = kept / sectors;

  PesMetrics m;
  m.samples = kept;
  m.revolutions = static_cast<int>(revs);
  const auto [lo, hi] = std::minmax_element(rpe.begin(), rpe.end());
  m.rpe_pp = *hi - *lo;

  // Per-sector variance about the sector mean, unbiased (R - 1), averaged over sectors.
  double var_sum = 0.0;
  for (int n = 0; n < sectors; ++n) {
    double s = 0.0;
    for (int64_t r = 0; r < revs; ++r) {
      const double e = pes[start + r * sectors + n] - rpe[n];
      s += e * e;
    }
    var_sum += s / static_cast<double>(revs - 1);
  }
  m.nrpe_3sigma = 3.0 * std::sqrt(var_sum / sectors);

  // Total: two-pass mean and unbiased variance over every kept sample.
  double mean = 0.0, sq = 0.0;
  for (int64_t k = start; k < static_cast<int64_t>(pes.size()); ++k) {
    mean += pes[k];
    sq += pes[k] * pes[k];
  }
  mean /= static_cast<double>(kept);
  double var = 0.0;
  for (int64_t k = start; k < static_cast<int64_t>(pes.size()); ++k)
    var += (pes[k] - mean) * (pes[k] - mean);
  m.total_3sigma = 3.0 * std::sqrt(var / static_cast<double>(kept - 1));
  m.rms = std::sqrt(sq / static_cast<double>(kept));

  const double pct = 100.0 / track_pitch;
  m.total_3sigma_pct_tp = m.total_3sigma * pct;
  m.rpe_pp_pct_tp = m.rpe_pp * pct;
  m.nrpe_3sigma_pct_tp = m.nrpe_3sigma * pct;
  return m;
}

}  // namespace hddservo::monitor
