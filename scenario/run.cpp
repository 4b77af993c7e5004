#include "scenario/run.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "common/plot.hpp"
#include "monitor/bode.hpp"
#include "monitor/pes_plots.hpp"
#include "plant/linear_model.hpp"

namespace hddservo::scenario {

SimResult simulate(const ScenarioSpec& spec) {
  ScenarioParts parts = build_parts(spec);
  SimResult r;
  r.trace = run_lockstep(*parts.plant, *parts.law, *parts.planner, spec.initial_position, spec.seeks, spec.samples(),
                         {.lead_samples = spec.realtime.lead_samples});
  r.seeks = monitor::seeks_from_trace(r.trace, spec.initial_position);
  r.summary = monitor::summarize(r.trace, r.seeks, {}, run_info(spec, parts.plant->info(), parts.law->name(), "sim"));
  return r;
}

std::vector<std::string> write_run_plots(const std::string& dir, const Trace& trace, const std::vector<monitor::SeekRecord>& seeks,
                                         const monitor::RunInfo& info, const plant::PlantModel* model) {
  std::vector<std::string> written;
  std::vector<double> t(trace.size());
  for (size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) * trace.sample_time_s;
  const std::string trace_path = dir + "/trace.svg";
  write_svg_panels(trace_path, info.scenario + " (" + info.mode + ")",
                   {{"position", "time [s]", info.output_unit, false, false,
                     {{"measured", t, trace.measured}, {"reference", t, trace.reference}}},
                    {"plant input (applied, after saturation)", "time [s]", info.input_unit, false, false,
                     {{"applied u", t, trace.applied_u}}}});
  written.push_back(trace_path);
  const std::vector<double> pes = monitor::following_pes(trace, seeks, info);
  for (const auto& p : monitor::write_pes_plots(dir, "following", pes, trace.sample_time_s, info.output_unit)) written.push_back(p);
  if (const auto* linear = dynamic_cast<const plant::LinearPlantModel*>(model)) {
    const std::string bode = dir + "/plant_bode.svg";
    monitor::write_bode_plot(bode, *linear, &linear->spec().continuous, linear->spec().input_delay_s);
    written.push_back(bode);
  }
  return written;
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
