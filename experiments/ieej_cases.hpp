#pragma once
// `servo sim SCENARIO --cases ...`: the IEEJ benchmark's plant variations of a scenario, one
// summary row per case plus their mean and worst (summary.json keys `cases`, `cases_mean`,
// `cases_worst`, docs/summary_json.md).
//
// Two paths give the same rows:
//  - reference: each case through scenario::simulate (the nodes in lockstep, the emulator's dense
//  plant), the
//    row taken from its summary;
//  - fast: the whole list through experiments::IeejBatch (the 2x2-block plant, the disturbance
//  record drawn
//    once; ieej_baseline batched in vector lanes, any other law through its nodes), the row
//    computed from the measured positions with the summary's definitions (PES = y - 0 over the
//    whole run, its 3-sigma from the sample variance; the benchmark metrics of
//    monitor/pes_metrics.hpp after the 10 ms drop). They agree with the reference to 1e-12 track in
//    the positions and 1e-9 relative in the metrics (tests/experiments/ieej_cases_test.cpp, every
//    case of every linear law).
// The fast path takes a scenario IeejBatch accepts (track following at 0, no seeks, a 2x2-modal
// plant in tracks); anything else runs on the reference path. A fast case whose PES is not finite
// or that fails the scenario's PES bound is re-run on the reference path, so a failing row (and its
// law_errors, the safety's verdict) is always the reference's; a finite loop has no law errors (the
// laws report bad_input or diverged only on non-finite values).
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

struct CasesOptions {
  bool reference_path = false;  // every case through scenario::simulate
  int threads = 1;  // cases of a law the batch runs case by case (results do not depend on it)
  // Called after each case (reference) or after the batch (fast): cases done, the last row.
  std::function<void(int64_t, const nlohmann::json&)> on_case = {};
};

struct CasesResult {
  nlohmann::json rows = nlohmann::json::array(), mean = nlohmann::json::object(),
                 worst = nlohmann::json::object();
  std::string path;           // "fast" or "reference"
  std::string why_reference;  // why the fast path was not taken ("" if it was, or --reference-path)
  int reference_reruns = 0;   // fast cases re-run on the reference path (failing or non-finite)
  int64_t samples = 0;        // loop samples simulated, all cases (reruns counted again)
};

// The metric keys of a row, of cases_mean and cases_worst.
const std::vector<std::string>& case_metric_keys();

// Why the fast path cannot run `spec` ("" when it can).
std::string fast_path_refusal(const scenario::ScenarioSpec& spec, const std::vector<int>& cases);

// Runs `cases` of the scenario at `scenario_path` (loaded with `overrides`, its controller replaced
// by `controller` if given).
CasesResult run_cases(const std::string& scenario_path, const scenario::Overrides& overrides,
                      const std::optional<Config>& controller, const std::vector<int>& cases,
                      const CasesOptions& options = {});

}  // namespace hddservo::experiments
