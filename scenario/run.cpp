#include "scenario/run.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace hddservo::scenario {

SimResult simulate(const ScenarioSpec& spec) {
  ScenarioParts parts = build_parts(spec);
  SimResult r;
  r.trace = run_lockstep(*parts.plant, *parts.law, *parts.planner, spec.initial_position, spec.seeks, spec.samples());
  r.seeks = monitor::seeks_from_trace(r.trace, spec.initial_position);
  r.summary = monitor::summarize(r.trace, r.seeks, {}, run_info(spec, parts, "sim"));
  return r;
}

void write_trace_csv(const std::string& path, const Trace& t) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  std::fprintf(f, "seq,t_s,measured,true_position,reference,target,u,applied_u,feedforward,seeking,control_missed\n");
  for (size_t k = 0; k < t.size(); ++k)
    std::fprintf(f, "%zu,%.9g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d\n", k, static_cast<double>(k) * t.sample_time_s,
                 t.measured[k], t.true_position[k], t.reference[k], t.target[k], t.u[k], t.applied_u[k], t.feedforward[k],
                 t.seeking[k], t.control_missed[k]);
  std::fclose(f);
}

}  // namespace hddservo::scenario
