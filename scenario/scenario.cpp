#include "scenario/scenario.hpp"

#include <cmath>
#include <stdexcept>

#include <filesystem>
#include "common/format.hpp"
#include "common/launch_key.hpp"
#include "controller/law_plugin.hpp"
#include "controller/runout_compensator.hpp"

namespace hddservo::scenario {
namespace {

// A section that is either inline or a path to another YAML file, relative to the scenario.
Config section(const Config& scenario, const std::string& key) {
  const Config c = scenario.at(key);
  if (c.is_map()) return c;
  const std::string rel = scenario.string(key);
  const std::filesystem::path p = std::filesystem::path(scenario.directory()) / rel;
  try {
    return Config::load_file(p.lexically_normal().string());
  } catch (const ConfigError& e) {
    scenario.fail(key, std::string("cannot load the file it names: ") + e.what());
  }
}

// The plant section with the scenario's plant_overrides applied. The section's own tree is changed
// in place, not a YAML::Clone of it: a clone carries no marks, and every error in the plant file
// then named line 1 instead of the key's line. The tree is this scenario's own (loaded for it by
// section() or inline in its file), so nothing else sees the change. An overriding entry is
// grafted: an error in it names the scenario file, its line and plant_overrides.KEY; an error in
// the plant's own keys names the plant file.
Config merged(Config base, const std::optional<Config>& overrides, const Overrides& o) {
  if (overrides) {
    if (!overrides->is_map()) overrides->fail("expected a mapping of plant keys to override");
    for (const std::string& key : overrides->keys())  // a null value too: it unsets the plant's key
      base.graft(key,
                 Config(overrides->node()[key], overrides->file(), overrides->path() + "." + key));
  }
  if (o.variation_case)
    base.graft("variation_case", Config(YAML::Node(*o.variation_case),
                                        "the command line (--cases or --case)", "variation_case"));
  return base;
}

// A command-line value of a scenario key, as the tree entry `path` (e.g. "realtime.time_scale") of
// a file named "SCENARIO: --flag": the loader reads it where it reads the file's key, so its errors
// name both.
Config command_line(const YAML::Node& value, const std::string& scenario_path,
                    const std::string& flag, const std::string& path) {
  return Config(value, scenario_path + ": " + flag, path);
}

// The realtime section with its include resolved and the command line's values put in it (file <
// the scenario's own keys < the command line). nullopt: the scenario has none and no value was
// given.
std::optional<Config> realtime_section(const Config& scenario, const std::string& path,
                                       const Overrides& o) {
  std::optional<Config> rt = scenario.find("realtime");
  if (rt) rt = rt->with_include(realtime_keys());
  const bool any = o.transport || o.spin_us || o.early_wake_us || o.time_scale || o.shield;
  if (!any) return rt;
  if (!rt) rt = Config(YAML::Node(YAML::NodeType::Map), path, "realtime");
  if (!rt->is_map()) rt->fail("expected a mapping of real-time settings");
  if (o.transport)
    rt->graft("transport",
              command_line(YAML::Node(*o.transport), path, "--transport", "realtime.transport"));
  if (o.spin_us)
    rt->graft("spin_us",
              command_line(YAML::Node(*o.spin_us), path, "--spin-us", "realtime.spin_us"));
  if (o.early_wake_us)
    rt->graft("early_wake_us", command_line(YAML::Node(*o.early_wake_us), path, "--early-wake-us",
                                            "realtime.early_wake_us"));
  if (o.time_scale)
    rt->graft("time_scale",
              command_line(YAML::Node(*o.time_scale), path, "--time-scale", "realtime.time_scale"));
  if (o.shield)
    rt->graft("shield", command_line(YAML::Node(*o.shield), path,
                                     *o.shield ? "--shield" : "--no-shield", "realtime.shield"));
  return rt;
}

ProcessRt process_rt(const std::optional<Config>& rt, const std::string& key, ProcessRt fallback) {
  if (!rt || !rt->has(key)) return fallback;
  const Config c = rt->at(key);
  c.expect_only({"priority", "cpu"});
  ProcessRt p;
  p.priority = static_cast<int>(c.integer("priority", fallback.priority, 0, 98));
  p.cpu = static_cast<int>(c.integer("cpu", fallback.cpu, -1, 1023));
  return p;
}

}  // namespace

const std::vector<std::string>& realtime_keys() {
  static const std::vector<std::string> keys{"time_scale",
                                             "lead_samples",
                                             "plant",
                                             "controller",
                                             "refgen",
                                             "monitor",
                                             "bridge",
                                             "intake",
                                             "relay",
                                             "transport",
                                             "spin_us",
                                             "early_wake_us",
                                             "controller_wake_us",
                                             "reserve_plant_cpu",
                                             "plant_clock",
                                             "shield"};
  return keys;
}

int64_t ScenarioSpec::samples() const {
  return static_cast<int64_t>(std::llround(duration_s / sample_time_s));
}

ScenarioSpec load_scenario(const std::string& path, const Overrides& o) {
  // The seeks list is bounded while it is scanned: a longer one is refused at the entry that goes
  // over, before a tree of it is built.
  Config c = Config::load_file(
      path, {{"seeks", kMaxSeeks, "per scenario (the reference generator's pool)"}});
  c.expect_only({"name", "description", "plant", "plant_overrides", "controller", "refgen",
                 "disturbances", "seed", "initial_position", "duration_s", "seeks", "settle_band",
                 "settle_window_s", "criteria", "realtime"});
  ScenarioSpec s{.file = path,
                 .name = c.string("name", std::filesystem::path(path).stem().string()),
                 .plant_config = merged(section(c, "plant"), c.find("plant_overrides"), o),
                 .controller_config = section(c, "controller"),
                 .refgen_config = section(c, "refgen"),
                 .disturbances = c.find("disturbances")};
  s.description = c.string("description", "");  // text for people: a string, never a structure
  s.seed = o.seed
               ? *o.seed
               : static_cast<uint64_t>(c.integer("seed", 1, 0, std::numeric_limits<long>::max()));
  s.initial_position = c.number("initial_position", 0.0, Range{});
  const Range duration_range{0.0, 3600.0, true};
  const double file_duration_s = c.number("duration_s", duration_range);
  if (o.duration_s)
    c.graft("duration_s",
            command_line(YAML::Node(*o.duration_s), path, "--duration", "duration_s"));
  s.duration_s = c.number("duration_s", duration_range);
  s.settle_band = c.number("settle_band", 0.1, Range::positive());
  s.settle_window_s = c.number("settle_window_s", 0.02, Range::positive());
  s.sample_time_s = s.plant_config.number("sample_time_s", Range{1e-7, 1.0});
  const double last_track = s.plant_config.number("last_track", 1e9, Range::positive());
  // The file that gives last_track (the plant file, or the scenario under plant_overrides).
  const std::string last_track_file = s.plant_config.has("last_track")
                                          ? s.plant_config.at("last_track").file()
                                          : s.plant_config.file();
  if (s.initial_position < 0.0 || s.initial_position > last_track)
    c.fail("initial_position",
           "expected a position in [0, " + format_exact(last_track) + "] (the plant's last_track)");
  if (auto seeks = c.find("seeks")) {
    if (!seeks->is_sequence()) seeks->fail("expected a list of { at_s: S, target: X }");
    for (size_t i = 0; i < seeks->size(); ++i) {
      const Config e = seeks->at(i);
      e.expect_only({"at_s", "target"});
      const double at = e.number("at_s", Range{0.0, file_duration_s});
      const double target = e.number("target", Range{});
      if (target < 0.0 || target > last_track)
        e.fail("target", "seek beyond the plant's stroke: expected a target in [0, " +
                             format_exact(last_track) + "] (last_track of " + last_track_file +
                             "), got " + format_exact(target));
      // A shorter run (--duration) keeps the seeks that start inside it.
      if (at < s.duration_s)
        s.seeks.push_back({static_cast<int64_t>(std::llround(at / s.sample_time_s)), target});
    }
  }
  if (auto cr = c.find("criteria")) {
    cr->expect_only({"settle_time_max_s", "pes_3sigma_max", "deadline_misses_max",
                     "skipped_samples_fraction_max"});
    s.criteria.skipped_samples_fraction_max =
        cr->number("skipped_samples_fraction_max", monitor::Criteria::kSkippedSamplesFractionMax,
                   Range::closed(0.0, 1.0));
    if (cr->has("settle_time_max_s"))
      s.criteria.settle_time_max_s = cr->number("settle_time_max_s", Range::positive());
    if (cr->has("pes_3sigma_max"))
      s.criteria.pes_3sigma_max = cr->number("pes_3sigma_max", Range::positive());
    if (cr->has("deadline_misses_max"))
      s.criteria.deadline_misses_max =
          cr->integer("deadline_misses_max", 0, std::numeric_limits<long>::max());
  }
  const std::optional<Config> rt = realtime_section(c, path, o);
  if (rt) {
    rt->expect_only(realtime_keys());
    s.realtime.time_scale = rt->number("time_scale", 1.0, Range::closed(1.0, 1000.0));
    s.realtime.lead_samples = static_cast<int>(rt->integer("lead_samples", 64, 1, 4096));
    s.realtime.transport = rt->enumerated("transport", TransportKind::shm, transport_names());
    s.realtime.spin_us = rt->number("spin_us", 0.0, Range::closed(0.0, 1000.0));
    s.realtime.early_wake_us =
        rt->number("early_wake_us", s.realtime.early_wake_us, Range::closed(0.0, 1000.0));
    s.realtime.reserve_plant_cpu = rt->boolean("reserve_plant_cpu", false);
    s.realtime.plant_clock = rt->enumerated("plant_clock", PlantClock::sleep, plant_clock_names());
    if (rt->has("controller_wake_us"))
      s.realtime.controller_wake_us =
          rt->number("controller_wake_us", 0.0, Range::closed(-1000.0, 1000.0));
  }
  s.realtime.plant = process_rt(rt, "plant", s.realtime.plant);
  s.realtime.controller = process_rt(rt, "controller", s.realtime.controller);
  s.realtime.refgen = process_rt(rt, "refgen", s.realtime.refgen);
  s.realtime.monitor = process_rt(rt, "monitor", s.realtime.monitor);
  s.realtime.bridge = process_rt(rt, "bridge", s.realtime.bridge);
  s.realtime.intake = process_rt(rt, "intake", s.realtime.intake);
  s.realtime.relay = process_rt(rt, "relay", s.realtime.relay);
  const bool plant_cpu_reserved = s.realtime.reserve_plant_cpu && s.realtime.plant.cpu >= 0;
  s.realtime.shield = rt ? rt->boolean("shield", false) : false;
  if (s.realtime.shield && !plant_cpu_reserved)
    rt->fail("shield",
             "true needs reserve_plant_cpu: true and a plant.cpu (the shield is the plant's CPU)");
  if (s.realtime.plant_clock == PlantClock::spin) {
    // A spinner takes its whole CPU: only on a CPU the launch keeps for it, and with nothing to
    // wake early from.
    const std::string at = rt->at("plant_clock").where() + ": spin ";
    if (!s.realtime.reserve_plant_cpu || s.realtime.plant.cpu < 0)
      throw ConfigError(
          at +
          "needs reserve_plant_cpu: true and a plant.cpu (a spinning plant takes its whole CPU)");
    if (s.realtime.early_wake_us != 0.0)  // from the file or --early-wake-us
      throw ConfigError(at + "polls the clock the whole period, so early_wake_us must be 0 (got " +
                        std::to_string(s.realtime.early_wake_us) + ")");
  }
  return s;
}

std::unique_ptr<plant::PlantEmulator> build_plant(const ScenarioSpec& s) {
  auto model = plant::make_plant_model(s.plant_config);
  auto disturbances = plant::make_disturbances(s.disturbances, model->info(), s.seed);
  const plant::SafetyConfig safety = plant::read_safety_config(s.plant_config, model->info());
  return std::make_unique<plant::PlantEmulator>(std::move(model), std::move(disturbances), safety);
}

PlantDesignModel build_design_model(const ScenarioSpec& s) {
  return plant::make_plant_model(s.plant_config)->design_model();
}

std::unique_ptr<controller::ControlLaw> build_law(const ScenarioSpec& s,
                                                  const PlantDesignModel& design) {
  controller::LawContext context(design);
  // A variation case's law sees the nominal plant too (LawContext::nominal).
  std::optional<PlantDesignModel> nominal;
  if (s.plant_config.has("variation_case") &&
      s.plant_config.integer("variation_case", 0, 0, 1000000) != 0) {
    const Config nominal_config(s.plant_config);  // a deep copy
    YAML::Node node = nominal_config.node();
    node["variation_case"] = 0;
    nominal = plant::make_plant_model(nominal_config)->design_model();
    context.nominal = &*nominal;
  }
  auto law = controller::make_law(s.controller_config, context);
  // Run-out compensation indexes sample k as sector k mod N: N must be the plant's revolution.
  if (const auto* c = dynamic_cast<const controller::RunoutCompensatedLaw*>(law.get())) {
    const long plant_sectors = s.plant_config.integer("servo_sectors", 0, 0, 100000);
    const int sectors = c->compensator().params().sectors;
    if (plant_sectors != sectors)
      s.controller_config.at("runout_compensation")
          .fail("sectors",
                "expected the plant's servo_sectors (" +
                    (plant_sectors > 0 ? std::to_string(plant_sectors)
                                       : std::string("none declared in ") + s.plant_config.file()) +
                    "), got " + std::to_string(sectors));
  }
  return law;
}

std::unique_ptr<refgen::SeekPlanner> build_planner(const ScenarioSpec& s,
                                                   const PlantDesignModel& design) {
  return refgen::make_planner(s.refgen_config, design);
}

ScenarioParts build_parts(const ScenarioSpec& s) {
  ScenarioParts p;
  p.plant = build_plant(s);
  const PlantDesignModel design = p.plant->model().design_model();
  p.planner = build_planner(s, design);
  p.law = build_law(s, design);
  return p;
}

int64_t wall_period_ns(const ScenarioSpec& s) {
  return static_cast<int64_t>(std::llround(s.sample_time_s * s.realtime.time_scale * 1e9));
}

plant::PlantNodeConfig plant_node_config(const ScenarioSpec& s) {
  plant::PlantNodeConfig c;
  c.samples = s.samples();
  c.initial_position = s.initial_position;
  // The watchdog is the real-time plant's (lockstep's run_lockstep builds its node without it).
  c.watchdog_samples =
      plant::read_safety_config(s.plant_config, plant::make_plant_model(s.plant_config)->info())
          .watchdog_samples;
  c.launch_key = launch_key_from_environment();
  return c;
}

controller::ControllerNodeConfig controller_node_config(const ScenarioSpec& s, bool lockstep,
                                                        bool send_predictions) {
  controller::ControllerNodeConfig c;
  c.samples = s.samples();
  c.initial_position = s.initial_position;
  c.period_ns = lockstep ? 0 : wall_period_ns(s);
  c.send_predictions = send_predictions;
  c.launch_key = launch_key_from_environment();
  // The plausibility check's reach (controller_node.hpp, (R)): the design model's rigid body and
  // the amplifier's limit; off for a plant that is not a rigid body at low frequency.
  const PlantDesignModel design = build_design_model(s);
  c.sample_time_s = design.info.sample_time_s;
  c.reach_input_limit = design.info.input_limit;
  try {
    c.reach_acceleration = measured_acceleration_constant(design);
  } catch (const std::invalid_argument&) {
    c.reach_acceleration = 0.0;
  }
  // The real-time plant's retract, which the reach allows for once it may have latched
  // (controller_node.hpp, (Rr)); lockstep's plant has no watchdog.
  if (!lockstep && c.reach_acceleration > 0.0 && c.reach_input_limit > 0.0) {
    const plant::SafetyConfig safety = plant::read_safety_config(s.plant_config, design.info);
    c.watchdog_samples = safety.watchdog_samples;
    c.retract_velocity = safety.retract_velocity;
    c.retract_input_limit = safety.retract_input_limit;
  }
  return c;
}

refgen::RefgenNodeConfig refgen_node_config(const ScenarioSpec& s, bool lockstep) {
  refgen::RefgenNodeConfig c;
  c.samples = s.samples();
  c.initial_position = s.initial_position;
  c.lead = s.realtime.lead_samples;
  c.launch_key = launch_key_from_environment();
  c.period_ns = lockstep ? 0 : wall_period_ns(s);
  return c;
}

std::string law_name(const ScenarioSpec& s) {
  const controller::LawKind law = controller::law_kind(s.controller_config);
  // A plugin's own name is in its library: the monitor (which builds no law) reads it there, so
  // that the summary names the law as the controller process and `servo sim` do
  // (PluginLaw::name()).
  if (law == controller::LawKind::plugin)
    return controller::plugin_law_identity(s.controller_config).law;
  if (law == controller::LawKind::fssmc && s.controller_config.has("adaptive"))
    return "fssmc_adaptive";
  return controller::law_kind_names().name(law);
}

monitor::RunInfo run_info(const ScenarioSpec& s, const PlantInfo& plant,
                          const std::string& law_name, const std::string& mode) {
  monitor::RunInfo r;
  r.scenario = s.name;
  r.mode = mode;
  r.plant = plant.name;
  r.law = law_name;
  if (controller::law_kind(s.controller_config) == controller::LawKind::plugin)
    r.law_library = controller::plugin_library_path(s.controller_config);
  r.output_unit = plant.output_unit;
  r.input_unit = plant.input_unit;
  r.settle_band = s.settle_band;
  r.settle_window_s = s.settle_window_s;
  r.initial_position = s.initial_position;
  r.time_scale = s.realtime.time_scale;
  // Rotating-media plants declare their servo sectors per revolution (ieej_v1: 220); positions in
  // tracks make the track pitch 1.
  r.sectors_per_revolution =
      static_cast<int>(s.plant_config.integer("servo_sectors", 0, 0, 100000));
  r.track_pitch = plant.output_unit == "track" ? 1.0 : 0.0;
  if (r.track_pitch == 0.0) r.sectors_per_revolution = 0;
  // The write gate (plant YAML, plant/safety.hpp): 15 % of the track pitch by default, the usual
  // practice; a plant in um has no track pitch here, so its gate needs the key.
  r.write_fault_threshold =
      s.plant_config.number("write_fault_threshold", 0.15 * r.track_pitch, Range::non_negative());
  r.write_reenable_samples = s.plant_config.integer("write_reenable_samples", 5, 1, 10000);
  r.criteria = s.criteria;
  return r;
}

}  // namespace hddservo::scenario
