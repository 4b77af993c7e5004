// The CNF paper's simulation claims on our models: CNF settles faster than PTOS (Table I), the
// scheduled CNF does not overshoot over seek lengths 1..1000 um, and the settling-time definition
// on known signals.
#include <gtest/gtest.h>

#include <cmath>

#include "experiments/cnf_experiment.hpp"
#include "monitor/seek_metrics.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kRoot = HDD_SOURCE_DIR;
Config load(const std::string& rel) { return Config::load_file(kRoot + "/config/" + rel); }

TEST(CnfExperiment, SettlingTimeOnSignalsWithKnownAnswers) {
  // y = r (1 - e^{-t / tau}) enters |y - r| <= band for good at t = tau ln(r / band); sampled at T
  // the first sample inside is k* = ceil(tau ln(r / band) / T), measured from the seek sample.
  const double T = 1e-4, tau = 1e-3, r = 100.0, band = 0.2;
  const int64_t start = 5;
  std::vector<double> y(400, 0.0);
  for (size_t k = start; k < y.size(); ++k)
    y[k] = r * (1.0 - std::exp(-static_cast<double>(k - start) * T / tau));
  const monitor::SeekMetrics m = monitor::seek_metrics(y, {}, start, 400, 0.0, r, band, T);
  const double k_star = std::ceil(tau * std::log(r / band) / T);
  EXPECT_TRUE(m.settled);
  EXPECT_NEAR(m.settling_time_s, k_star * T, 1e-12);
  EXPECT_DOUBLE_EQ(m.overshoot, 0.0);
  // A late excursion outside the band restarts the clock: settling ends one sample after it.
  y[300] = r + 2.0 * band;
  const monitor::SeekMetrics m2 = monitor::seek_metrics(y, {}, start, 400, 0.0, r, band, T);
  EXPECT_NEAR(m2.settling_time_s, (300 + 1 - start) * T, 1e-12);
  EXPECT_NEAR(m2.overshoot, 2.0 * band, 1e-12);
}

TEST(CnfExperiment, CnfSettlesAtLeast20PercentFasterThanPtos) {
  // Table I's claim (34 % and 27 %), on the 4th-order model with the estimator, the paper's gains.
  const Config plant = load("plants/cnf_st31276a.yaml");
  const Config ptos = load("controllers/ptos.yaml"), cnf = load("controllers/cnf.yaml");
  for (const auto& [seek, band] : {std::pair{100.0, 0.2}, std::pair{300.0, 0.5}}) {
    LawSeekOptions o;
    o.band = band;
    const LawSeekResult a = run_law_seek(plant, ptos, seek, o);
    const LawSeekResult b = run_law_seek(plant, cnf, seek, o);
    ASSERT_TRUE(a.metrics.settled);
    ASSERT_TRUE(b.metrics.settled);
    EXPECT_LE(b.metrics.settling_time_s, 0.8 * a.metrics.settling_time_s)
        << seek << " um: PTOS " << a.metrics.settling_time_s * 1e3 << " ms, CNF "
        << b.metrics.settling_time_s * 1e3 << " ms";
    EXPECT_LE(b.metrics.peak_abs_u, 3.0);
    EXPECT_LE(a.metrics.peak_abs_u, 3.0);
  }
}

TEST(CnfExperiment, ScheduledCnfSweepOvershootBound) {
  // Bound: overshoot <= the settle band, 0.2 % of the seek length (at least 0.01 um). Why this
  // bound: the linear part alone (damping 0.3) would overshoot by exp(-pi 0.3 / sqrt(1 - 0.09)) =
  // 37 %; the nonlinear part is designed to damp the approach fully (at rho = -beta both poles of
  // (38) are real), so any overshoot left comes from the unmodelled 2.5 kHz resonance and the
  // estimator lag and must stay small enough not to delay settling, i.e. within the band.
  const Config plant = load("plants/cnf_st31276a.yaml");
  const Config cnf = load("controllers/cnf_scheduled.yaml");
  for (double seek : {1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0}) {
    LawSeekOptions o;
    o.band = sweep_band(seek);
    o.window_s = 0.05;
    const LawSeekResult r = run_law_seek(plant, cnf, seek, o);
    EXPECT_TRUE(r.metrics.settled) << seek;
    EXPECT_LE(r.metrics.overshoot, sweep_band(seek)) << seek << " um";
    EXPECT_LE(r.metrics.peak_abs_u, 3.0);
  }
}

}  // namespace
}  // namespace hddservo::experiments
