#pragma once
// One IEEJ variation case of a scenario through both simulators over the first `duration_s`: the
// node-based `servo sim` (scenario::simulate) and the fast batch (experiments/ieej_batch.hpp), with
// the largest difference of their measured positions: what the agreement tests compare.
#include <algorithm>
#include <cmath>
#include <string>

#include "experiments/ieej_batch.hpp"
#include "scenario/run.hpp"

namespace hddservo::experiments {

struct FastAndNodes {
  scenario::SimResult nodes;
  BatchResult fast;            // one lane, measured positions kept
  double max_abs_diff = -1.0;  // max_k |y_fast - y_nodes| [track]; -1 when the lengths differ
};

inline FastAndNodes fast_and_nodes(const std::string& scenario_path, int variation_case,
                                   double duration_s) {
  scenario::Overrides o;
  o.duration_s = duration_s;
  o.variation_case = variation_case;
  FastAndNodes r;
  r.nodes = scenario::simulate(scenario::load_scenario(scenario_path, o));
  scenario::Overrides nominal;  // the batch takes the nominal scenario and its cases
  nominal.duration_s = duration_s;
  const IeejBatch batch(scenario::load_scenario(scenario_path, nominal), {variation_case});
  r.fast = batch.run(batch.record(), {.keep_measured = true});
  const std::vector<double>& y = r.fast.measured[0];
  if (y.size() != r.nodes.trace.measured.size()) return r;
  r.max_abs_diff = 0.0;
  for (size_t k = 0; k < y.size(); ++k)
    r.max_abs_diff = std::max(r.max_abs_diff, std::abs(y[k] - r.nodes.trace.measured[k]));
  return r;
}

}  // namespace hddservo::experiments
