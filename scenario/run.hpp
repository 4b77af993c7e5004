#pragma once
// `servo sim`: a scenario run offline in lockstep, summarised with the same schema as a real-time run.
#include <nlohmann/json.hpp>
#include <string>

#include "scenario/scenario.hpp"

namespace hddservo::scenario {

struct SimResult {
  Trace trace;
  std::vector<monitor::SeekRecord> seeks;
  nlohmann::json summary;
};

SimResult simulate(const ScenarioSpec& spec);

// Trace as CSV (one row per sample), for plotting elsewhere and for golden comparisons.
void write_trace_csv(const std::string& path, const Trace& trace);

}  // namespace hddservo::scenario
