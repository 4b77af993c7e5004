// servo tune (experiments/law_tuning.hpp): on a one-parameter problem the tuner finds the optimum a
// fine 1-D scan of the same objective finds; the seed makes runs identical; the tuned point meets
// the margin constraints; bad keys, bounds out of order and a law without a linear model are
// refused with exit 2 naming the key.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/config.hpp"
#include "experiments/law_tuning.hpp"

namespace hddservo::experiments {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

TuneOptions notch_problem() {
  TuneOptions o;
  o.law_path = kRoot + "/config/controllers/ieej_baseline_tustin.yaml";
  o.scenario_path = kRoot + "/config/scenarios/ieej_follow.yaml";
  o.margins_reference_law = kRoot + "/config/controllers/ieej_baseline_tustin.yaml";
  o.overrides.duration_s = 0.1;  // 10 revolutions
  o.cases = {1, 8, 14, 27};
  o.params = {{"notches.0.frequency_hz", 3800.0, 5600.0}};
  o.margin_constraints = false;
  o.max_evals = 40;
  return o;
}

// The tuner against a 1-D scan of the very objective (LawTuner::evaluate) on a 2 Hz grid over the
// bounds: COBYLA's best is no worse than the grid's best plus 1e-4 relative (the grid's own
// resolution: the score moves by less than that within 2 Hz near the minimum) and lies within 10 Hz
// of the grid's argmin, which is inside the bounds (not at an end).
TEST(LawTuning, FindsTheOptimumOfAFineOneDimensionalScan) {
  const TuneOptions o = notch_problem();
  const LawTuner tuner(o);
  double best = 1e300, best_f = 0.0;
  for (double f = 3800.0; f <= 5600.0; f += 2.0) {
    const double s = tuner.evaluate({f}).score;
    if (s < best) best = s, best_f = f;
  }
  const TuneResult r = tuner.tune();
  std::printf(
      "scan: %.6g at %.1f Hz; tuner: %.6g at %.3f Hz after %d evaluations (%s); start %.6g\n", best,
      best_f, r.after.score, r.params[0].after, r.evaluations, r.stop_reason.c_str(),
      r.before.score);
  EXPECT_LE(r.after.score, best * (1.0 + 1e-4));
  EXPECT_GT(best_f, 3800.0);
  EXPECT_LT(best_f, 5600.0);
  EXPECT_NEAR(r.params[0].after, best_f, 10.0);
  EXPECT_LT(r.after.score, r.before.score);  // the start (4100 Hz) is not the optimum
}

// The same seed gives the same run bit for bit (two starts: the second drawn from the seed).
TEST(LawTuning, TheSeedMakesRunsIdentical) {
  TuneOptions o = notch_problem();
  o.starts = 2;
  o.max_evals = 12;
  const TuneResult a = LawTuner(o).tune(), b = LawTuner(o).tune();
  EXPECT_EQ(a.params[0].after, b.params[0].after);
  EXPECT_EQ(a.after.score, b.after.score);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

// With margins constrained, the tuned point keeps, on every case, the gain and phase margins and
// max |S| of the reference law (here the law itself, so its start is feasible on the boundary).
TEST(LawTuning, TheTunedPointMeetsTheMarginConstraints) {
  TuneOptions o = notch_problem();
  o.margin_constraints = true;
  o.max_evals = 25;
  const TuneResult r = LawTuner(o).tune();
  ASSERT_TRUE(r.before.feasible());
  ASSERT_TRUE(r.after.feasible());
  EXPECT_LE(r.after.score, r.before.score);
  ASSERT_EQ(r.after.margins.size(), o.cases.size());
  for (size_t i = 0; i < o.cases.size(); ++i) {
    const CaseMargins &m = r.after.margins[i], &ref = r.reference_margins[i];
    EXPECT_TRUE(m.stable);
    EXPECT_GE(m.gain_margin_db, ref.gain_margin_db - 1e-9) << "case " << o.cases[i];
    EXPECT_GE(m.phase_margin_deg, ref.phase_margin_deg - 1e-8) << "case " << o.cases[i];
    EXPECT_LE(m.peak_sensitivity_db, ref.peak_sensitivity_db + 1e-9) << "case " << o.cases[i];
  }
}

TEST(LawTuning, TheToolRefusesBadKeysBoundsAndLawsWithExitTwoNamingTheKey) {
  namespace fs = std::filesystem;
  const std::string tool = std::string(HDD_BINARY_DIR) + "/tools/hddservo_tune";
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("tune_refusals_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "tuned.yaml", err = dir / "stderr.txt";
  const std::string law = kRoot + "/config/controllers/ieej_baseline_tustin.yaml";
  const std::string ptos = kRoot + "/config/controllers/ptos.yaml";
  for (const auto& [args, expected] : std::vector<std::pair<std::string, std::string>>{
           {law + " --param notches.9.frequency_hz", "notches.9"},
           {law + " --param notches.0.no_such_key", "no key 'notches.0.no_such_key'"},
           {law + " --param numerator.0=2:1", "numerator.0: bounds out of order"},
           {law + " --param notches", "notches: expected a number"},
           {ptos + " --param u_max", "ptos.yaml: law: "},
           {law + " --param numerator.0 --objective worst", "--objective: expected worst_nrpe"}}) {
    const std::string cmd = tool + " " + args + " --duration 0.05 --cases 1 --out " + out.string() +
                            " 2>" + err.string() + " >/dev/null";
    const int rc = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 2) << args << ": " << text.str();
    EXPECT_NE(text.str().find(expected), std::string::npos) << args << ": " << text.str();
    EXPECT_FALSE(fs::exists(out)) << args << ": wrote the tuned law";
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hddservo::experiments
