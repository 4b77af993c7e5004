#pragma once
// `servo tune LAW.yaml --param KEY[=LO:HI].. [--objective ..]`: tunes numbers of a law file against
// the IEEJ benchmark's plant variations, scored on the fast simulator (experiments/ieej_batch.hpp),
// under margin constraints computed as `servo loop --case N` computes them (scenario/loop.hpp),
// with NLopt's derivative-free local methods. docs/tuning.md says why those methods and how the
// problem is posed.
//
// The problem, in the parameters p (dotted keys of the law file: `numerator.2`,
// `notches.0.frequency_hz`; a map by key, a list by index) scaled to z in [0, 1]^n (p_i = lo_i +
// z_i (hi_i - lo_i)):
//   minimise J(p) = worst_nrpe:   max over cases c of NRPE 3-sigma_c [% TP]
//                   worst_rpepp:  max_c RPE p-p_c [% TP]
//                   weighted:W1,W2: W1 max_c NRPE_c + W2 max_c RPE_c
//   subject to, per case c, against the reference law's loop on the same case (default: the
//   benchmark's example, config/controllers/ieej_baseline.yaml):
//     g1_c = GM_ref,c - GM_c <= 0 [dB],  g2_c = (PM_ref,c - PM_c) / 10 <= 0 [deg / 10],
//     g3_c = |S|max_c - |S|max_ref,c <= 0 [dB],  g4_c = 1 while the closed loop is unstable, else
//     -1.
// A margin the reference has no crossover for (NaN) is not constrained; one the candidate lacks
// where the reference has it counts as violated (g = 10). An unscored candidate (a non-finite PES:
// unstable) scores kUnstableScore, so the search sees a wall, not a NaN.
#include <yaml-cpp/yaml.h>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"

namespace hddservo::experiments {

struct TuneParamRequest {
  std::string key;
  std::optional<double> lo, hi;  // both or neither (then the relative default)
};
// "KEY" or "KEY=LO:HI". Throws std::invalid_argument naming the argument.
TuneParamRequest parse_tune_param(const std::string& arg);

struct TuneObjective {
  enum class Kind { worst_nrpe, worst_rpepp, weighted } kind = Kind::worst_nrpe;
  double w_nrpe = 1.0, w_rpepp = 0.0;
  std::string text = "worst_nrpe";
};
TuneObjective parse_tune_objective(const std::string& text);

struct TuneOptions {
  std::string law_path;
  std::string scenario_path;      // the track-following scenario the cases run on
  scenario::Overrides overrides;  // e.g. a shorter duration_s
  std::vector<int> cases;         // empty: every variation case of the scenario's plant
  std::vector<TuneParamRequest> params;
  TuneObjective objective;
  std::string method =
      "cobyla";  // cobyla (constraints as NLopt inequality constraints) or bobyqa (as penalties)
  uint64_t seed = 1;
  int starts =
      1;  // start 1 is the law's own values; further starts uniform in the bounds from `seed`
  int max_evals = 200;  // per start
  bool margin_constraints = true;
  std::string margins_reference_law;  // the law whose per-case margins bound the candidate's
  double relative_default = 0.5;      // bounds [v (1 - r), v (1 + r)] when none are given
};

struct TunedParam {
  std::string key;
  double lo = 0.0, hi = 0.0, before = 0.0, after = 0.0;
};

struct CaseMargins {
  bool stable = false;
  double crossover_hz = NAN, phase_margin_deg = NAN, gain_margin_db = NAN,
         peak_sensitivity_db = NAN;
};

struct TuneEvaluation {
  double score = 0.0;                          // J
  double worst_nrpe = 0.0, worst_rpepp = 0.0;  // [% TP]
  std::vector<CaseMargins> margins;            // per case (empty without margin constraints)
  std::vector<double> constraints;             // g, 4 per case
  double max_violation = 0.0;                  // max(0, max g)
  bool feasible() const { return max_violation <= 1e-9; }
};

struct TuneResult {
  std::vector<TunedParam> params;
  std::vector<int> cases;
  TuneEvaluation before, after;
  std::vector<CaseMargins> reference_margins;
  int evaluations = 0;
  std::string stop_reason;  // NLopt's result of the best start
};

inline constexpr double kUnstableScore = 1e6;

class LawTuner {
 public:
  // Loads and checks everything (keys, bounds, that the fast path runs the law and that it has a
  // linear model when margins are constrained): throws std::invalid_argument naming the file and
  // key.
  explicit LawTuner(const TuneOptions& options);
  ~LawTuner();
  LawTuner(const LawTuner&) = delete;
  LawTuner& operator=(const LawTuner&) = delete;

  const std::vector<TunedParam>& params() const { return params_; }
  const std::vector<int>& cases() const { return cases_; }
  // The law file's tree with `values` (one per parameter, in physical units) set.
  YAML::Node law_with(const std::vector<double>& values) const;
  TuneEvaluation evaluate(const std::vector<double>& values) const;
  // Runs the search; `progress(evaluations done, budget, best score)` after each evaluation.
  TuneResult tune(const std::function<void(int, int, double)>& progress = {}) const;

 private:
  struct Impl;
  Impl* impl_;
  TuneOptions options_;
  std::vector<TunedParam> params_;
  std::vector<int> cases_;
};

// The tuned law as YAML: a header of comments (tuned from which file, the objective, the score
// before and after, the command), then the law's tree with the tuned values.
std::string tuned_law_yaml(const LawTuner& tuner, const TuneResult& result,
                           const TuneOptions& options, const std::string& command);
// TUNED.json: the parameters (bounds, before, after), the objective, the scores, the margins per
// case.
nlohmann::json tune_result_json(const TuneResult& result, const TuneOptions& options,
                                const std::string& command);

}  // namespace hddservo::experiments
