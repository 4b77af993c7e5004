#include "monitor/live_status.hpp"

#include <cmath>
#include <cstdio>

#include "common/write_gate.hpp"

namespace hddservo::monitor {

int64_t status_window_samples(double sample_time_s) {
  return static_cast<int64_t>(std::llround(1.0 / sample_time_s));
}

std::string status_line(const TraceBuilder& builder, const RunInfo& info, double sample_time_s,
                        int64_t last_status_seq, const std::string& peaks) {
  const int64_t seq = builder.last_position_seq();
  const int64_t window = status_window_samples(sample_time_s);
  const double pes3 = builder.recent_following_3sigma(window);
  const auto& c = builder.counts();
  std::string timing;
  if (info.write_fault_threshold >
      0.0) {  // the write gate over the last second's following samples
    WriteGate gate(info.write_fault_threshold, info.write_reenable_samples);
    gate.restart();
    for (double e : builder.recent_following_pes(window)) gate.on_sample(e);
    timing += " | write inhibit " +
              std::to_string(gate.counts().inhibit_ratio() * 100.0).substr(0, 5) + " %, " +
              std::to_string(gate.counts().writes_over_threshold) + " over threshold while enabled";
  }
  for (const auto& s : builder.timing())
    timing += " | " + s.process + " wake p99 " + std::to_string(s.wake.quantile_ns(0.99) / 1000) +
              " us, miss " + std::to_string(s.deadline_misses);
  char line[256];
  std::snprintf(line, sizeof line,
                "t=%.1f s sample %lld (+%lld/s) PES 3-sigma (last 1 s following) %.4g %s",
                static_cast<double>(seq + 1) * sample_time_s, static_cast<long long>(seq),
                static_cast<long long>(seq - last_status_seq), pes3, info.output_unit.c_str());
  return std::string(line) + peaks + " | pos " + std::to_string(c.positions) + " ctl " +
         std::to_string(c.controls) + " ref " + std::to_string(c.references) + timing;
}

nlohmann::json summary_core(const nlohmann::json& summary) {
  nlohmann::json core = nlohmann::json::object();
  for (const char* key : kSummaryCoreKeys)
    if (summary.contains(key)) core[key] = summary[key];
  return core;
}

}  // namespace hddservo::monitor
