// Discrete SMC (Zheng, Chen & Tomizuka, eqs. (2), (8)-(11)): the reaching law and its band in
// simulation of the error dynamics (2), the boundary layer with sat(s/phi), the closed loop through
// update() on the double-integrator plant, and the configure-time refusals.
#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.hpp"
#include "controller/law.hpp"
#include "controller/smc.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;
constexpr double kT = 3.7879e-5, kKv = 951.2, kKy = 3.937e6;

SmcParams paper_params(double h2, double phi, double D, double Va) {
  SmcParams p;
  p.sample_time_s = kT;
  p.kv = kKv;
  p.ky = kKy;
  p.h2 = h2;
  p.q = 0.1 / kT;
  p.epsilon = 1e-4;
  p.phi = phi;
  p.D = D;
  p.Va = Va;
  return p;
}

// Eq. (2) written out here independently of the law: A = [[1, T], [0, 1]], B = [T^2 ky kv / 2, T ky
// kv].
struct ErrorDynamics {
  double e1, e2;
  void step(double u, double d, double va) {
    const double k = kKy * kKv;
    const double n1 = e1 + kT * e2 + kT * kT * k / 2.0 * (u + d) + va;
    const double n2 = e2 + kT * k * (u + d);
    e1 = n1;
    e2 = n2;
  }
};

TEST(Smc, ReachingLawEq9AndBandEq11HoldWithSgn) {
  // phi -> 0: sat(s/phi) = sgn(s), the paper's analysis (sec. 3.1) applies exactly.
  const double D = 1e-4, Va = 1e-3, h2 = 2e-4;
  SmcLaw law(paper_params(h2, 1e-300, D, Va));
  const double HB = kT * kT * kKy * kKv / 2.0 + h2 * kT * kKy * kKv;
  EXPECT_NEAR(law.HB(), HB, 1e-12 * HB);
  const double beta = HB * D + Va;
  EXPECT_NEAR(law.beta(), beta, 1e-12 * beta);
  const double qT = 0.1, epsT = 1e-4 * kT;
  const double Delta = (epsT + 2.0 * beta) / (1.0 - qT);  // eq. (11)
  EXPECT_NEAR(law.band(), Delta, 1e-12 * Delta);

  Rng rng(7);
  ErrorDynamics e{5.0, 0.0};  // 5 tracks off
  bool inside = false;
  int reached_at = -1, flips = 0, steps_inside = 0;
  for (int k = 0; k < 4000; ++k) {
    const double s = e.e1 + h2 * e.e2;
    const double d = D * (2.0 * rng.uniform() - 1.0), va = Va * (2.0 * rng.uniform() - 1.0);
    const double u = law.control(e.e1, e.e2);
    e.step(u, d, va);
    const double s_next = e.e1 + h2 * e.e2;
    // Eqs. (9)-(11): gamma(k) = beta - HB d sgn(s) - va sgn(s) in [0, 2 beta],
    // s(k+1) = (|s| - Delta(k)) (1 - qT) sgn(s),  Delta(k) = (eps T + gamma(k)) / (1 - qT).
    const double sg = s > 0 ? 1.0 : -1.0;
    const double gamma = beta - HB * d * sg - va * sg;
    ASSERT_GE(gamma, -1e-15);
    ASSERT_LE(gamma, 2.0 * beta + 1e-15);
    const double Dk = (epsT + gamma) / (1.0 - qT);
    ASSERT_NEAR(s_next, (std::abs(s) - Dk) * (1.0 - qT) * sg, 1e-9 * std::max(std::abs(s), Delta))
        << k;
    if (!inside) {
      if (std::abs(s) > Delta) {
        // Approach: monotone, no crossing (condition (a) of Gao et al.).
        ASSERT_LT(std::abs(s_next), std::abs(s)) << k;
        if (std::abs(s_next) > Delta) {
          ASSERT_GT(s_next * s, 0.0) << k;
        }
      }
      if (std::abs(s_next) <= Delta) {
        inside = true;
        reached_at = k + 1;
      }
    } else {
      // Condition (c): stays in the band [-Delta, Delta] thereafter.
      ASSERT_LE(std::abs(s_next), Delta * (1.0 + 1e-9)) << k;
      ++steps_inside;
      if (std::abs(s) < Dk && s_next * s < 0.0)
        ++flips;  // condition (b): zigzag when |s| < Delta(k)
    }
  }
  ASSERT_TRUE(inside);
  // Finite-time reaching: |s| shrinks by at least the factor (1 - qT) per step: 5 track -> Delta in
  // < 80 steps.
  EXPECT_LT(reached_at,
            static_cast<int>(std::ceil(std::log(Delta / 5.0) / std::log(1.0 - qT))) + 1);
  EXPECT_GT(flips, steps_inside / 2);
}

TEST(Smc, BoundaryLayerKeepsSWithinItsLinearBound) {
  // With sat(s/phi), inside |s| <= phi: s(k+1) = rho s(k) + (HB d + va),  rho = 1 - qT - (eps T +
  // beta)/phi, so |s| ends below beta / (1 - |rho|) (when that is < phi).
  const double D = 1e-4, Va = 1e-3, h2 = 2e-4, phi = 0.05;
  SmcLaw law(paper_params(h2, phi, D, Va));
  const double rho = 1.0 - 0.1 - (1e-4 * kT + law.beta()) / phi;
  const double bound = law.beta() / (1.0 - std::abs(rho));
  ASSERT_LT(bound, phi);
  Rng rng(11);
  ErrorDynamics e{2.0, -100.0};
  double worst_late = 0.0;
  for (int k = 0; k < 6000; ++k) {
    const double u = law.control(e.e1, e.e2);
    e.step(u, D * (2.0 * rng.uniform() - 1.0), Va * (2.0 * rng.uniform() - 1.0));
    if (k > 3000) worst_late = std::max(worst_late, std::abs(e.e1 + h2 * e.e2));
  }
  EXPECT_LE(worst_late, bound * (1.0 + 1e-9));
  EXPECT_GT(worst_late,
            0.2 * bound);  // the disturbance does push s around: the bound is not vacuous
}

TEST(Smc, ClosedLoopThroughUpdateDecaysAtTheReachingPole) {
  // Double integrator plant of eqs. (1)-(2), the law with its velocity estimator: the loop poles
  // are the reaching pole 1 - qT - eps T/phi (~ 0.9), the sliding pole (1 - c)/(1 + c), c = T/(2
  // h2), and the estimator's double pole. From a 1-track offset the error decays at the slowest:
  // 0.9 per sample.
  const Config pc = Config::load_file(kRoot + "/config/plants/double_integrator.yaml");
  auto plant = plant::make_plant_model(pc);
  const LawContext ctx(plant->design_model());
  const Config lc =
      Config::parse("law: smc\nh2: 2.0e-4\nphi: 1.0\nobserver_pole: 0.3\n", "smc_test.yaml");
  auto law = make_law(lc, ctx);
  ASSERT_EQ(law->name(), "smc");
  plant->reset(1.0);
  law->reset(1.0);
  std::vector<double> y;
  for (int k = 0; k < 200; ++k) {
    ControlInput in;
    in.seq = k;
    in.measured = plant->position();
    y.push_back(in.measured);
    ControlOutput out;
    ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
    ASSERT_EQ(out.n_u, plant->info().control_substeps);
    double d[kMaxSubsteps] = {};
    plant->advance(out.u, d, out.n_u);
  }
  // Not at 1 track any more, and the late decay rate is the reaching pole.
  const double rate = std::log(std::abs(y[150] / y[60])) / 90.0;
  EXPECT_NEAR(rate, std::log(0.9), 0.02 * std::abs(std::log(0.9)));
  EXPECT_LT(std::abs(y[199]), 1e-6);
}

TEST(Smc, EstimatorConvergesToTheTrueVelocity) {
  // Current estimator on eq. (2): error dynamics A - L C A with a double pole at p; after 60 steps
  // the error is ~ 60 p^59 of the initial one.
  SmcParams p = paper_params(2e-4, 1.0, 0.0, 0.0);
  p.observer_pole = 0.5;
  const NominalErrorModel m(p);
  SmcVelocityEstimator est(m);
  est.reset(0.0);
  ErrorDynamics truth{0.0, 3000.0};  // 3000 track/s, unknown to the estimator
  for (int k = 0; k < 60; ++k) {
    est.correct(truth.e1);
    const double u = 1e-3 * std::sin(0.1 * k);
    est.predict(u);
    truth.step(u, 0.0, 0.0);
  }
  est.correct(truth.e1);
  EXPECT_NEAR(est.velocity(), truth.e2, 3000.0 * 1e-12);
}

TEST(Smc, RefusesAnUnstableBoundaryLayer) {
  const Config pc = Config::load_file(kRoot + "/config/plants/double_integrator.yaml");
  auto plant = plant::make_plant_model(pc);
  const LawContext ctx(plant->design_model());
  // beta = HB D + Va = 31 * 1e-3 + 0 = 0.031 track, phi = 0.01: pole 0.9 - 3.1 = -2.2.
  const Config lc = Config::parse("law: smc\nh2: 2.0e-4\nphi: 0.01\nD: 1.0e-3\n", "bad_smc.yaml");
  try {
    make_law(lc, ctx);
    FAIL() << "accepted an unstable boundary layer";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad_smc.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("unstable boundary layer"), std::string::npos) << m;
    EXPECT_NE(m.find("phi = 0.01"), std::string::npos) << m;
  }
}

TEST(Smc, BadKeysAreRefusedWithFileAndKey) {
  const Config pc = Config::load_file(kRoot + "/config/plants/double_integrator.yaml");
  auto plant = plant::make_plant_model(pc);
  const LawContext ctx(plant->design_model());
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    try {
      make_law(Config::parse(text, "smc_keys.yaml"), ctx);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("smc_keys.yaml"), std::string::npos) << m;
      EXPECT_NE(m.find(needle), std::string::npos) << m;
    }
  };
  expect_error("law: smc\nphi: 1.0\n", "h2");                       // required
  expect_error("law: smc\nh2: 2.0e-4\nphi: 1.0\nqT: 1.5\n", "qT");  // 1 - qT > 0
  expect_error("law: smc\nh2: -1\nphi: 1.0\n", "h2");               // h2 > 0
  expect_error("law: smc\nh2: 2.0e-4\nphi: 1.0\nh3: 1\n", "h3");    // misspelt key
  // The limits of eq. (8) at their edges: 0 < qT < 1 and 0 <= epsilon < 1, both ends open where the
  // paper's inequalities are strict (a pole at 1 - qT = 0 or an epsilon of 1 is not a reaching
  // law).
  auto expect_ok = [&](const std::string& text) {
    EXPECT_NO_THROW(make_law(Config::parse(text, "smc_keys.yaml"), ctx)) << text;
  };
  const std::string base = "law: smc\nh2: 2.0e-4\nphi: 1.0\n";
  expect_error(base + "qT: 1.0\n", "qT");
  expect_error(base + "qT: 0\n", "qT");
  expect_error(base + "qT: .nan\n", "qT");
  expect_ok(base + "qT: 0.999\n");
  expect_ok(base + "qT: 1.0e-6\n");
  expect_error(base + "epsilon: 1.0\n", "epsilon");
  expect_error(base + "epsilon: -1.0e-9\n", "epsilon");
  expect_ok(base + "epsilon: 0\n");
  expect_ok(base + "epsilon: 0.999\n");
  expect_error("law: smc\nh2: 2.0e-4\nphi: 0\n", "phi");
  expect_error("law: smc\nh2: 0\nphi: 1.0\n", "h2");
}

}  // namespace
}  // namespace hddservo::controller
