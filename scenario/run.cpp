#include "scenario/run.hpp"

#include <yaml-cpp/yaml.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/plot.hpp"
#include "controller/law_plugin.hpp"
#include "monitor/bode.hpp"
#include "monitor/pes_plots.hpp"
#include "monitor/trace_builder.hpp"
#include "plant/linear_model.hpp"
#include "report/report.hpp"
#include "scenario/loop.hpp"

namespace hddservo::scenario {

SimResult simulate(const ScenarioSpec& spec, const ControllerMissRecord* controller_misses) {
  ScenarioParts parts = build_parts(spec);
  SimResult r;
  std::string safety;
  r.trace = run_lockstep(
      *parts.plant, *parts.law, *parts.planner, spec.initial_position, spec.seeks, spec.samples(),
      {.lead_samples = spec.realtime.lead_samples,
       .safety_json = &safety,
       .controller_misses = controller_misses,
       .watchdog_samples =
           controller_misses != nullptr ? plant_node_config(spec).watchdog_samples : 0});
  r.seeks = monitor::seeks_from_trace(r.trace, spec.initial_position);
  monitor::RunInfo info = run_info(spec, parts.plant->info(), parts.law->name(), "sim");
  r.summary = monitor::summarize(r.trace, r.seeks, {}, info);
  // Lockstep runs every sample in one process: complete by construction.
  const auto n = static_cast<int64_t>(r.trace.size());
  r.summary.completed = n == spec.samples();
  r.summary.samples_expected = spec.samples();
  r.summary.samples_seen = n;
  r.summary.log_complete = true;
  r.summary.safety = nlohmann::json::parse(safety);
  // A law plugin that allocated in update() breaks the real-time rule the loop's counter enforces
  // live.
  if (const std::string why = controller::plugin_allocation_failure(*parts.law); !why.empty())
    r.summary.fail(why);
  if (controller_misses != nullptr) {
    monitor::ControllerMissesReplayed replayed{.record = controller_misses->source};
    for (const IrregularControl& c : controller_misses->controls) {
      if (c.verdict != plant::ControlVerdict::accepted)
        ++replayed.refused_controls;
      else if (c.in_force_at < 0)
        ++replayed.never_in_force;
      else
        ++replayed.late_answers;
    }
    for (const auto& run : controller_misses->unpublished) replayed.unpublished_ticks += run.second;
    for (const SupersededAnswer& a : controller_misses->superseded)
      replayed.superseded_positions += a.superseded;
    r.summary.controller_misses_replayed = replayed;
  }
  return r;
}

std::vector<std::string> write_run_plots(const std::string& dir, const Trace& trace,
                                         const std::vector<monitor::SeekRecord>& seeks,
                                         const monitor::RunInfo& info,
                                         const plant::PlantModel* model) {
  std::vector<std::string> written;
  std::vector<double> t(trace.size());
  for (size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) * trace.sample_time_s;
  const std::string trace_path = dir + "/trace.svg";
  write_svg_panels(trace_path, info.scenario + " (" + info.mode + ")",
                   {{"position",
                     "time [s]",
                     info.output_unit,
                     false,
                     false,
                     {{"measured", t, trace.measured}, {"reference", t, trace.reference}}},
                    {"plant input (applied, after saturation)",
                     "time [s]",
                     info.input_unit,
                     false,
                     false,
                     {{"applied u", t, trace.applied_u}}}});
  written.push_back(trace_path);
  const std::vector<double> pes = monitor::following_pes(trace, seeks, info);
  for (const auto& p :
       monitor::write_pes_plots(dir, "following", pes, trace.sample_time_s, info.output_unit))
    written.push_back(p);
  if (const auto* linear = dynamic_cast<const plant::LinearPlantModel*>(model)) {
    const std::string bode = dir + "/plant_bode.svg";
    monitor::write_bode_plot(bode, *linear, &linear->spec().continuous,
                             linear->spec().input_delay_s);
    written.push_back(bode);
  }
  return written;
}

namespace {

// A relative `file:` inside a disturbance section names a file next to the scenario, and a law
// plugin's `library:` one next to its law file; written elsewhere, the resolved scenario must name
// them absolutely.
YAML::Node absolute_files(const YAML::Node& node, const std::string& directory) {
  YAML::Node out = YAML::Clone(node);
  if (out.IsMap()) {
    for (auto kv : out) {
      const std::string key = kv.first.as<std::string>();
      if ((key == "file" || key == "library") && kv.second.IsScalar() && !directory.empty()) {
        const std::filesystem::path p(kv.second.as<std::string>());
        if (p.is_relative())
          out[key] = std::filesystem::absolute(std::filesystem::path(directory) / p)
                         .lexically_normal()
                         .string();
      } else {
        out[key] = absolute_files(kv.second, directory);
      }
    }
  } else if (out.IsSequence()) {
    for (size_t i = 0; i < out.size(); ++i) out[i] = absolute_files(out[i], directory);
  }
  return out;
}

YAML::Node process_rt_node(const ProcessRt& p) {
  YAML::Node n;
  n["priority"] = p.priority;
  n["cpu"] = p.cpu;
  return n;
}

}  // namespace

std::string resolved_scenario_yaml(const ScenarioSpec& s) {
  YAML::Node root;
  root["name"] = s.name;
  root["description"] = "resolved from " + s.file;
  root["plant"] = absolute_files(s.plant_config.node(), s.plant_config.directory());
  root["controller"] = absolute_files(s.controller_config.node(), s.controller_config.directory());
  root["refgen"] = absolute_files(s.refgen_config.node(), s.refgen_config.directory());
  if (s.disturbances)
    root["disturbances"] = absolute_files(s.disturbances->node(), s.disturbances->directory());
  root["seed"] = s.seed;
  root["initial_position"] = s.initial_position;
  root["duration_s"] = s.duration_s;
  YAML::Node seeks(YAML::NodeType::Sequence);
  for (const SeekSpec& k : s.seeks) {
    YAML::Node e;
    e["at_s"] = static_cast<double>(k.start_seq) *
                s.sample_time_s;  // load_scenario rounds it back to start_seq
    e["target"] = k.target;
    seeks.push_back(e);
  }
  root["seeks"] = seeks;
  root["settle_band"] = s.settle_band;
  root["settle_window_s"] = s.settle_window_s;
  YAML::Node criteria(YAML::NodeType::Map);
  if (s.criteria.settle_time_max_s) criteria["settle_time_max_s"] = *s.criteria.settle_time_max_s;
  if (s.criteria.pes_3sigma_max) criteria["pes_3sigma_max"] = *s.criteria.pes_3sigma_max;
  if (s.criteria.deadline_misses_max)
    criteria["deadline_misses_max"] = *s.criteria.deadline_misses_max;
  criteria["skipped_samples_fraction_max"] = s.criteria.skipped_samples_fraction_max;
  root["criteria"] = criteria;
  YAML::Node rt;
  rt["time_scale"] = s.realtime.time_scale;
  rt["lead_samples"] = s.realtime.lead_samples;
  rt["plant"] = process_rt_node(s.realtime.plant);
  rt["controller"] = process_rt_node(s.realtime.controller);
  rt["refgen"] = process_rt_node(s.realtime.refgen);
  rt["monitor"] = process_rt_node(s.realtime.monitor);
  rt["bridge"] = process_rt_node(s.realtime.bridge);
  rt["intake"] = process_rt_node(s.realtime.intake);
  rt["relay"] = process_rt_node(s.realtime.relay);
  rt["transport"] = transport_names().name(s.realtime.transport);
  rt["plant_clock"] = plant_clock_names().name(s.realtime.plant_clock);
  rt["spin_us"] = s.realtime.spin_us;
  rt["early_wake_us"] = s.realtime.early_wake_us;
  rt["reserve_plant_cpu"] = s.realtime.reserve_plant_cpu;
  rt["shield"] = s.realtime.shield;
  if (s.realtime.controller_wake_us) rt["controller_wake_us"] = *s.realtime.controller_wake_us;
  root["realtime"] = rt;
  YAML::Emitter out;
  out.SetDoublePrecision(17);  // every number reads back to the same double
  out << root;
  return std::string(out.c_str()) + "\n";
}

void write_resolved_scenario(const std::string& path, const ScenarioSpec& spec) {
  const std::string text = resolved_scenario_yaml(spec);
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  out << text;
  if (!out) throw std::runtime_error(path + ": write failed");
}

void write_run_record(const std::string& dir, const ScenarioSpec& spec) {
  std::filesystem::create_directories(dir);
  write_resolved_scenario(dir + "/scenario.yaml", spec);
  monitor::write_json(dir + "/machine.json", report::machine_info());
  // The loop's frequency response (scenario/loop.hpp) for the report; a law without a linear model,
  // or a model the analysis refuses, is recorded as such rather than stopping the run.
  nlohmann::json loop;
  try {
    loop = loop_json(analyze_scenario_loop(spec));
  } catch (const std::exception& e) {
    loop = {{"scenario", spec.name},
            {"linear", false},
            {"why_not", std::string("loop analysis failed: ") + e.what()}};
  }
  monitor::write_json(dir + "/loop.json", loop);
}

void write_trace_csv(const std::string& path, const Trace& t) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr)
    throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  std::fprintf(f,
               "seq,t_s,measured,true_position,reference,target,u,applied_u,feedforward,seeking,"
               "control_missed\n");
  for (size_t k = 0; k < t.size(); ++k)
    std::fprintf(f, "%zu,%.9g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d\n", k,
                 static_cast<double>(k) * t.sample_time_s, t.measured[k], t.true_position[k],
                 t.reference[k], t.target[k], t.u[k], t.applied_u[k], t.feedforward[k],
                 t.seeking[k], t.control_missed[k]);
  // A full disk shows in the stream's error flag (a buffered fprintf's failure) or in the last
  // flush. A failed write leaves its errno (every later one fails alike).
  int err = std::ferror(f) ? (errno != 0 ? errno : EIO) : 0;
  if (std::fflush(f) != 0) err = errno;
  if (std::fclose(f) != 0 && err == 0) err = errno;
  if (err != 0) {
    std::remove(path.c_str());  // a truncated trace is not left to be read as the run's
    throw std::runtime_error(path + ": cannot write (" + std::strerror(err) + ")");
  }
}

}  // namespace hddservo::scenario
