// `servo sim --cases` (experiments/ieej_cases.hpp): the fast path and the reference path (every
// case through scenario::simulate) give the same rows. On every case of every linear law the fast
// path runs (ieej_baseline with followdemo.m's notches and with Tustin notches, batched; the same
// law as one state_space realization and pd_lead, through their nodes): positions to 1e-12 track,
// each row's metrics to 1e-9 relative, the same passed and law_errors, and cases_mean / cases_worst
// to 1e-9 relative.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "experiments/ieej_batch.hpp"
#include "experiments/ieej_cases.hpp"
#include "scenario/run.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kDir = std::string(HDD_SOURCE_DIR) + "/config/";

struct LawCase {
  const char* scenario;
  const char* controller;  // "" for the scenario's own
  int cases;
};

void expect_near_relative(const nlohmann::json& fast, const nlohmann::json& ref,
                          const std::string& key, const std::string& where) {
  ASSERT_TRUE(fast.contains(key)) << where << " " << key;
  ASSERT_TRUE(ref.contains(key)) << where << " " << key;
  const double f = fast[key], r = ref[key];
  EXPECT_NEAR(f, r, 1e-9 * std::abs(r)) << where << " " << key;
}

TEST(IeejCases, FastPathEqualsReferenceOnEveryCaseOfEveryLinearLaw) {
  const LawCase laws[] = {
      {"scenarios/ieej_follow.yaml", "", 30},
      {"scenarios/ieej_follow.yaml", "controllers/ieej_baseline_tustin.yaml", 30},
      {"scenarios/ieej_follow.yaml", "controllers/ieej_baseline_state_space.yaml", 30},
      {"scenarios/ieej_follow_pd_lead.yaml", "", 30},
      {"scenarios/ieej_v2_follow.yaml", "", 54}};
  Overrides o;
  o.duration_s = 0.1;  // 10 revolutions (2640 samples): 9 whole ones after the 10 ms drop
  for (const LawCase& law : laws) {
    const std::string path = kDir + law.scenario;
    std::optional<Config> controller;
    if (*law.controller != '\0') controller = Config::load_file(kDir + law.controller);
    std::vector<int> all;
    for (int c = 1; c <= law.cases; ++c) all.push_back(c);
    const std::string name = std::string(law.scenario) + " " + law.controller;
    const CasesResult fast = run_cases(path, o, controller, all);
    const CasesResult ref = run_cases(path, o, controller, all, {.reference_path = true});
    ASSERT_EQ(fast.path, "fast") << name << ": " << fast.why_reference;
    EXPECT_EQ(fast.reference_reruns, 0) << name;
    ASSERT_EQ(ref.path, "reference");
    ASSERT_EQ(fast.rows.size(), all.size());
    ASSERT_EQ(ref.rows.size(), all.size());
    // Positions: the batch's against each case's `servo sim` trace.
    ScenarioSpec spec = load_scenario(path, o);
    if (controller) spec.controller_config = *controller;
    const IeejBatch batch(spec, all);
    const BatchResult b = batch.run(batch.record(), {.keep_measured = true});
    double worst_position = 0.0;
    for (size_t i = 0; i < all.size(); ++i) {
      const std::string where = name + " case " + std::to_string(all[i]);
      Overrides oc = o;
      oc.variation_case = all[i];
      ScenarioSpec cs = load_scenario(path, oc);
      if (controller) cs.controller_config = *controller;
      const SimResult sim = simulate(cs);
      ASSERT_EQ(b.measured[i].size(), sim.trace.measured.size()) << where;
      double worst = 0.0;
      for (size_t k = 0; k < sim.trace.measured.size(); ++k)
        worst = std::max(worst, std::abs(b.measured[i][k] - sim.trace.measured[k]));
      EXPECT_LT(worst, 1e-12) << where;
      worst_position = std::max(worst_position, worst);
      const nlohmann::json &f = fast.rows[i], &r = ref.rows[i];
      EXPECT_EQ(f["case"], r["case"]) << where;
      EXPECT_EQ(f["label"], r["label"]) << where;
      EXPECT_EQ(f["benchmark_label"], r["benchmark_label"]) << where;
      EXPECT_EQ(f["passed"], r["passed"]) << where;
      EXPECT_EQ(f["law_errors"], r["law_errors"]) << where;
      for (const auto& k : case_metric_keys()) expect_near_relative(f, r, k, where);
    }
    for (const auto& k : case_metric_keys()) {
      expect_near_relative(fast.mean, ref.mean, k, name + " cases_mean");
      expect_near_relative(fast.worst, ref.worst, k, name + " cases_worst");
    }
    std::printf("%s: %d cases, max |y_fast - y_ref| = %.3g track\n", name.c_str(), law.cases,
                worst_position);
  }
}

// A scenario the batch cannot run (a seek scenario, starting off track 0) goes to the reference
// path, says why, and gives the reference's row.
TEST(IeejCases, AScenarioTheFastSimulatorRefusesRunsOnTheReferencePath) {
  Overrides o;
  o.duration_s = 0.02;
  const std::string path = kDir + "scenarios/demo_seek_ieej.yaml";
  const CasesResult r = run_cases(path, o, std::nullopt, {3});
  const CasesResult ref = run_cases(path, o, std::nullopt, {3}, {.reference_path = true});
  EXPECT_EQ(r.path, "reference");
  EXPECT_NE(r.why_reference.find("ieej batch: "), std::string::npos) << r.why_reference;
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0], ref.rows[0]);
}

}  // namespace
}  // namespace hddservo::experiments
