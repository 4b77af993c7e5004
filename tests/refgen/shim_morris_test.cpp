// Shim & Morris closed-form seek profiles on vcm_emf (config/plants/vcm_emf.yaml).
#include "refgen/shim_morris.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "plant/model.hpp"

namespace hddservo::refgen {
namespace {

const std::string kPlant = std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml";
constexpr double kVlim = 11.0;        // [V]
constexpr double kVelLim = 5.9055e6;  // [track/s]

struct Fixture {
  std::unique_ptr<plant::PlantModel> plant = plant::make_plant_model(Config::load_file(kPlant));
  std::unique_ptr<SeekPlanner> base;
  const ShimMorrisPlanner* shim = nullptr;
  explicit Fixture(const std::string& extra = "") {
    base = make_planner(
        Config::parse(
            "{profile: shim, velocity_limit_track_per_s: 5.9055e6, voltage_limit_v: 11.0" + extra +
                "}",
            "shim_test.yaml"),
        plant->design_model());
    shim = dynamic_cast<const ShimMorrisPlanner*>(base.get());
  }
};

std::vector<double> levels(int n) {
  std::vector<double> w;
  for (int i = 1; i <= n; ++i) w.push_back(static_cast<double>(i) / (n + 1));
  return w;
}

double max_didt(const ShimMorrisPlanner& p, const SeekSolution& s, const std::vector<double>& w) {
  std::vector<Vec3> x;
  std::vector<double> u;
  p.simulate(s, w, x, u);
  double m = 0.0;
  for (size_t k = 1; k < x.size(); ++k) m = std::max(m, std::abs(x[k](2) - x[k - 1](2)));
  return m / p.model().sample_time_s;
}

// Final state at k_f within the search's stated tolerances: |pos| <= 0.05 track, |vel| <= 50
// track/s, |cur| <= 0.01 A, checked on the profile that plan() produces by the recursion (2),
// independent of the table's prediction; in both directions.
TEST(ShimMorris, FinalStateNearRestAtTargetForEveryLength) {
  Fixture f;
  ASSERT_NE(f.shim, nullptr);
  std::vector<ReferenceSample> prof;
  for (double D : {1.0, 10.0, 100.0, 1000.0, 10000.0, 50000.0}) {
    for (double sign : {1.0, -1.0}) {
      const double from = 50000.0, to = from + sign * D;
      f.base->plan(from, to, prof);
      ASSERT_GE(prof.size(), 3u);
      EXPECT_NEAR(prof.front().position, from, 1e-12);
      EXPECT_NEAR(prof.back().position, to, 0.05) << D;
      EXPECT_NEAR(prof.back().velocity, 0.0, 50.0) << D;
      EXPECT_NEAR(prof.back().current, 0.0, 0.01) << D;
      EXPECT_EQ(prof.back().feedforward, 0.0);
    }
  }
}

// Section IV: the table's block sums equal the direct summation of eq. (3) with explicit matrix
// powers, X(kf) = sum_j Phi^{kf-1-j} Gamma u(j), to 1e-9 relative, for four and five stages, with
// and without intermediate levels; the recursion baseline gives the same solve.
TEST(ShimMorris, TableEqualsDirectSummationOfEq3) {
  Fixture f;
  const ShimMorrisPlanner& P = *f.shim;
  const std::vector<std::pair<double, SeekTiming>> cases = {{1000.0, {4, 0, 10, 21, 34}},
                                                            {10000.0, {5, 24, 46, 68, 81}},
                                                            {50000.0, {5, 24, 229, 251, 264}},
                                                            {30.0, {4, 0, 5, 12, 20}}};
  for (const auto& [D, t] : cases) {
    for (int n = 0; n <= 2; ++n) {
      const auto w = levels(n);
      const SeekSolution s = P.solve(D, t, w);
      ASSERT_TRUE(s.valid);
      const std::vector<double> u = voltage_sequence(t, w, s.u_max, s.u_min, s.u_cv);
      Vec3 X = Vec3::Zero();
      for (int j = 0; j < t.k_f; ++j) {
        Mat3 power = Mat3::Identity();
        for (int i = 0; i < t.k_f - 1 - j; ++i) power = power * P.model().Phi;
        X += power * P.model().Gamma * u[static_cast<size_t>(j)];
      }
      const Vec3 predicted = s.final_error + Vec3(D, 0.0, 0.0);
      EXPECT_LE((predicted - X).norm(), 1e-9 * X.norm()) << D << " n=" << n;
      const SeekSolution r = P.solve_by_recursion(D, t, w);
      EXPECT_NEAR(r.u_max, s.u_max, 1e-9 * std::abs(s.u_max));
      EXPECT_NEAR(r.u_min, s.u_min, 1e-9 * std::abs(s.u_min));
    }
  }
}

// The weighted pseudo-inverse (6) is the minimiser of e' R^-1 e: perturbing U in any direction
// raises the cost.
TEST(ShimMorris, PseudoInverseMinimisesWeightedResidual) {
  Fixture f;
  const ShimMorrisPlanner& P = *f.shim;
  const SeekTiming t{4, 0, 10, 21, 34};
  const SeekSolution s = P.solve(1000.0, t, {});
  const std::vector<double> base = voltage_sequence(t, {}, s.u_max, s.u_min, 0.0);
  const Mat3 W = P.params().R.inverse();
  for (double dmax : {-1e-3, 0.0, 1e-3})
    for (double dmin : {-1e-3, 0.0, 1e-3}) {
      if (dmax == 0.0 && dmin == 0.0) continue;
      const std::vector<double> u = voltage_sequence(t, {}, s.u_max + dmax, s.u_min + dmin, 0.0);
      Vec3 x = Vec3::Zero();
      for (double v : u) x = P.model().Phi * x + P.model().Gamma * v;
      const Vec3 e = x - Vec3(1000.0, 0.0, 0.0);
      EXPECT_GT(e.dot(W * e), s.cost);
    }
}

// The k_f search never exceeds the supply or the velocity limit, over lengths 1 .. 50000 tracks.
TEST(ShimMorris, SearchRespectsSupplyAndVelocityLimit) {
  Fixture f;
  std::vector<ReferenceSample> prof;
  for (int i = 0; i <= 24; ++i) {
    const double D = std::round(std::pow(10.0, 4.7 * i / 24.0));
    f.base->plan(0.0, D, prof);
    for (const auto& s : prof) {
      ASSERT_LE(std::abs(s.feedforward), kVlim) << D;
      ASSERT_LE(std::abs(s.velocity), kVelLim) << D;
    }
  }
}

// Long seeks coast (five stages) at the velocity limit; short ones do not (four stages).
TEST(ShimMorris, StageCountFollowsTheVelocityLimit) {
  Fixture f;
  EXPECT_EQ(f.shim->search(100.0, {}).timing.stages, 4);
  EXPECT_EQ(f.shim->search(1000.0, {}).timing.stages, 4);
  const SeekSolution s = f.shim->search(50000.0, {});
  EXPECT_EQ(s.timing.stages, 5);
  // Coasting voltage holds v_cv = 0.95 limit at zero current: u_cv = Ke v / (Ra TPI) with Ke =
  // 0.04756 V s/rad, Ra TPI = 0.05 m x 3.937e6 track/m  ->  0.95 x 5.9055e6 x 0.04756 / 196850.4
  // = 1.3554 V.
  EXPECT_NEAR(s.u_cv, 0.95 * 5.9055e6 * 0.04756 / (0.05 * 1e5 / 0.0254), 1e-6);
}

// Intermediate levels (10)-(11): with the timing re-chosen for them, max |di/dt| falls with 1 and
// with 2 levels (measured on the 1000- and 10000-track seeks); at the 0-level timing it is
// reported, not asserted.
TEST(ShimMorris, IntermediateLevelsLowerDidtOnceTimingIsRechosen) {
  Fixture f;
  for (double D : {1000.0, 10000.0}) {
    const SeekSolution s0 = f.shim->search(D, {});
    const SeekSolution s1 = f.shim->search(D, levels(1));
    const SeekSolution s2 = f.shim->search(D, levels(2));
    const double d0 = max_didt(*f.shim, s0, {}), d1 = max_didt(*f.shim, s1, levels(1)),
                 d2 = max_didt(*f.shim, s2, levels(2));
    EXPECT_LT(d1, d0) << D;
    EXPECT_LT(d2, d1) << D;
  }
}

// Section IV's transition table: never faster than the exact minimum, at most a few samples slower.
TEST(ShimMorris, TransitionTableTimingCloseToExactSearch) {
  Fixture f;
  ShimMorrisPlanner fast(f.shim->model(), f.shim->params());
  std::vector<double> grid;
  for (int i = 0; i < 12; ++i) grid.push_back(std::round(std::pow(10.0, 4.0 * i / 11.0)));
  fast.build_transition_table(grid);
  for (double D : {3.0, 42.0, 420.0, 2500.0, 7000.0}) {
    const int exact = f.shim->search(D, {}).timing.k_f;
    const int table = fast.fast_timing(D, {}).timing.k_f;
    EXPECT_GE(table, exact) << D;
    EXPECT_LE(table, exact + 3) << D;
  }
}

TEST(ShimMorris, RefusesSeeksItCannotPlan) {
  Fixture f;
  std::vector<ReferenceSample> prof;
  try {
    f.base->plan(0.0, 2e5, prof);
    FAIL() << "beyond last_track accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("outside the data band [0, 100000] (last_track)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(f.base->plan(0.0, -5.0, prof), std::invalid_argument);
  EXPECT_THROW(f.base->plan(0.0, std::nan(""), prof), std::invalid_argument);
  Fixture short_table(", table_length: 64");
  try {
    short_table.base->plan(0.0, 50000.0, prof);
    FAIL() << "seek longer than the table accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no profile within 64 samples (table_length)"),
              std::string::npos)
        << e.what();
  }
}

// timing: exact (the default) searches every seek and builds no transition table; table builds it
// at configure time (Section IV); a misspelt name is refused at its line with both names.
TEST(ShimMorris, TimingNamesPickTheSearchAndAMisspeltOneIsRefused) {
  EXPECT_EQ(Fixture().shim->params().timing, ShimTiming::exact);
  EXPECT_EQ(Fixture().shim->transition_table(), nullptr);
  EXPECT_EQ(Fixture(", timing: exact").shim->transition_table(), nullptr);
  const Fixture table(", timing: table");
  EXPECT_EQ(table.shim->params().timing, ShimTiming::table);
  EXPECT_NE(table.shim->transition_table(), nullptr);
  auto plant = plant::make_plant_model(Config::load_file(kPlant));
  try {
    make_planner(Config::parse("profile: shim\nvelocity_limit_track_per_s: 5.9e6\ntiming: fast\n",
                               "bad_timing.yaml"),
                 plant->design_model());
    FAIL() << "accepted timing: fast";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "bad_timing.yaml:3: timing: expected one of exact, table, got \"fast\"");
  }
}

TEST(ShimMorris, BadConfigNamesFileAndKey) {
  auto plant = plant::make_plant_model(Config::load_file(kPlant));
  try {
    make_planner(Config::parse("{profile: shim}", "bad_refgen.yaml"), plant->design_model());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_refgen.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("velocity_limit_track_per_s"), std::string::npos)
        << e.what();
  }
  try {
    make_planner(
        Config::parse(
            "{profile: shim, velocity_limit_track_per_s: 1e6, intermediate_levels: [0.7, 0.3]}",
            "bad_levels.yaml"),
        plant->design_model());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("intermediate_levels"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ascending"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hddservo::refgen
