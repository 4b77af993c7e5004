#include "experiments/ieej_cases.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "experiments/ieej_batch.hpp"
#include "plant/ieej_model.hpp"
#include "scenario/run.hpp"

namespace hddservo::experiments {
namespace {

int ieej_version(const scenario::ScenarioSpec& spec) {
  return plant::ieej_benchmark_version(plant::plant_model_kind(spec.plant_config));
}

nlohmann::json row_head(int c, int version) {
  return {{"case", c},
          {"label", plant::ieej_variation_label(c, version)},
          {"benchmark_label",
           c > 0 ? plant::ieej_benchmark_label(c, version) : std::string("nominal")}};
}

scenario::ScenarioSpec case_spec(const std::string& path, const scenario::Overrides& overrides,
                                 const std::optional<Config>& controller, int c) {
  scenario::Overrides o = overrides;
  o.variation_case = c;
  scenario::ScenarioSpec s = scenario::load_scenario(path, o);
  if (controller) s.controller_config = *controller;
  return s;
}

// The reference row: the case's own `servo sim` summary.
nlohmann::json reference_row(const scenario::ScenarioSpec& spec, int c, int version) {
  const scenario::SimResult r = scenario::simulate(spec);
  nlohmann::json row = row_head(c, version);
  row["passed"] = r.summary["passed"];
  row["law_errors"] = r.summary["law_errors"];
  for (const auto& k : case_metric_keys())
    if (r.summary["pes"].contains(k)) row[k] = r.summary["pes"][k];
  return row;
}

// The fast row from the measured positions: monitor::summarize's definitions for track following at
// 0 with no seeks (PES window [0, n), mean then the sum of squared deviations, sigma = sqrt(sq / (n
// - 1)); the bound criteria.pes_3sigma_max on 3 sigma) and the batch's benchmark metrics. nullopt
// when the PES is not finite or the bound fails: the caller runs the reference then.
std::optional<nlohmann::json> fast_row(const std::vector<double>& y, const monitor::PesMetrics& m,
                                       const monitor::Criteria& criteria, int c, int version) {
  double mean = 0.0, sq = 0.0;
  for (double e : y) mean += e;
  mean /= static_cast<double>(y.size());
  for (double e : y) sq += (e - mean) * (e - mean);
  const double total_3sigma = 3.0 * std::sqrt(sq / static_cast<double>(y.size() - 1));
  if (!std::isfinite(total_3sigma) || !std::isfinite(m.nrpe_3sigma_pct_tp) ||
      !std::isfinite(m.rpe_pp_pct_tp) || !std::isfinite(m.total_3sigma_pct_tp))
    return std::nullopt;
  if (criteria.pes_3sigma_max && total_3sigma > *criteria.pes_3sigma_max) return std::nullopt;
  nlohmann::json row = row_head(c, version);
  row["passed"] = true;
  row["law_errors"] = 0;
  row["total_3sigma_pct_tp"] = m.total_3sigma_pct_tp;
  row["nrpe_3sigma_pct_tp"] = m.nrpe_3sigma_pct_tp;
  row["rpe_pp_pct_tp"] = m.rpe_pp_pct_tp;
  row["total_3sigma"] = total_3sigma;
  return row;
}

}  // namespace

const std::vector<std::string>& case_metric_keys() {
  static const std::vector<std::string> keys = {"total_3sigma_pct_tp", "nrpe_3sigma_pct_tp",
                                                "rpe_pp_pct_tp", "total_3sigma"};
  return keys;
}

std::string fast_path_refusal(const scenario::ScenarioSpec& spec, const std::vector<int>& cases) {
  try {
    const IeejBatch batch(spec, cases);
    return "";
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

CasesResult run_cases(const std::string& path, const scenario::Overrides& overrides,
                      const std::optional<Config>& controller, const std::vector<int>& cases,
                      const CasesOptions& options) {
  CasesResult out;
  if (cases.empty()) throw std::invalid_argument("--cases: no cases");
  scenario::ScenarioSpec spec = scenario::load_scenario(path, overrides);
  if (controller) spec.controller_config = *controller;
  const int version = ieej_version(spec);
  const int64_t n = spec.samples();
  std::vector<std::optional<nlohmann::json>> rows(cases.size());
  std::unique_ptr<IeejBatch> batch;
  if (!options.reference_path) {
    try {
      batch = std::make_unique<IeejBatch>(spec, cases);
    } catch (const std::exception& e) {
      // Refused (std::invalid_argument: not a scenario it runs) or failed to build a case's parts:
      // the reference path runs it, and a configuration error then comes with the reference's own
      // wording.
      out.why_reference = e.what();
    }
  }
  int64_t done = 0;
  if (batch) {
    out.path = "fast";
    const BatchResult r =
        batch->run(batch->record(), {.keep_measured = true, .threads = options.threads});
    out.samples += n * static_cast<int64_t>(cases.size());
    for (size_t i = 0; i < cases.size(); ++i)
      rows[i] = fast_row(r.measured[i], r.metrics[i], spec.criteria, cases[i], version);
    done = static_cast<int64_t>(
        std::count_if(rows.begin(), rows.end(), [](const auto& row) { return row.has_value(); }));
    if (options.on_case && done > 0) options.on_case(done, nlohmann::json(nullptr));
  } else {
    out.path = "reference";
  }
  for (size_t i = 0; i < cases.size(); ++i) {
    if (rows[i]) continue;
    if (batch) ++out.reference_reruns;
    rows[i] = reference_row(case_spec(path, overrides, controller, cases[i]), cases[i], version);
    out.samples += n;
    if (options.on_case) options.on_case(++done, *rows[i]);
  }
  for (const auto& row : rows) {
    for (const auto& k : case_metric_keys())
      if (row->contains(k)) {
        const double v = (*row)[k];
        out.mean[k] = out.mean.value(k, 0.0) + v / static_cast<double>(cases.size());
        out.worst[k] = std::max(out.worst.value(k, -1e300), v);
      }
    out.rows.push_back(*row);
  }
  return out;
}

}  // namespace hddservo::experiments
