#include "experiments/fssmc_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "common/plot.hpp"
#include "controller/fssmc.hpp"
#include "monitor/pes_metrics.hpp"
#include "plant/disturbance.hpp"
#include "plant/emulator.hpp"
#include "refgen/planners.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;

using nlohmann::json;

double vibration_main_peak_hz(int preset) {
  switch (preset) {
    case 1: return 1200.0;
    case 2: return 900.0;
    case 3: return 2500.0;
    default: throw std::invalid_argument("vibration preset must be 1, 2 or 3");
  }
}

FollowResult run_follow(const Config& plant_config, const Config& law_config, const FollowOptions& o) {
  auto model = plant::make_plant_model(plant_config);
  const plant::PlantInfo info = model->info();
  auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  std::ostringstream d;
  d << "sensor_noise_sigma: " << o.sensor_noise_sigma << "\nforce_noise_sigma: " << o.force_noise_sigma << "\n";
  if (o.vibration > 0) d << "audio_vibration: { preset: " << o.vibration << " }\n";
  const std::optional<Config> dist = Config::parse(d.str(), "fssmc_experiment disturbances");
  plant::PlantEmulator emulator(std::move(model), plant::make_disturbances(dist, info, o.seed));
  const refgen::StepPlanner planner;
  const double T = info.sample_time_s;
  const int64_t n = static_cast<int64_t>(std::llround(o.duration_s / T));
  FollowResult r;
  r.law = law->name();
  r.trace = run_lockstep(emulator, *law, planner, 0.0, {}, n);
  const size_t drop = static_cast<size_t>(std::llround(o.drop_s / T));
  for (size_t k = drop; k < r.trace.size(); ++k) {
    const double e = r.trace.measured[k] - r.trace.reference[k];
    r.finite = r.finite && std::isfinite(e) && std::abs(e) < 1e3;
    r.pes.push_back(e);
    r.vibration.push_back(r.trace.output_disturbance[k]);
  }
  if (!r.finite) {
    r.total_3sigma = std::numeric_limits<double>::infinity();
    return r;
  }
  double mean = 0.0;
  for (double v : r.pes) mean += v;
  mean /= static_cast<double>(r.pes.size());
  double var = 0.0;
  for (double v : r.pes) var += (v - mean) * (v - mean);
  r.total_3sigma = 3.0 * std::sqrt(var / static_cast<double>(r.pes.size() - 1));
  return r;
}

PeakSensitivity measure_peak_sensitivity(const Config& plant_config, const Config& law_config, uint64_t seed) {
  FollowOptions o;
  o.vibration = 0;
  o.duration_s = 2.0;
  o.drop_s = 0.05;
  o.sensor_noise_sigma = 0.05;
  o.force_noise_sigma = 0.0;
  o.seed = seed;
  const FollowResult r = run_follow(plant_config, law_config, o);
  PeakSensitivity out;
  if (!r.finite) {
    out.max_gain = std::numeric_limits<double>::infinity();
    return out;
  }
  const double T = r.trace.sample_time_s;
  const auto sp = monitor::welch_spectrum(r.pes, T, 1024);
  const double white = o.sensor_noise_sigma * std::sqrt(2.0 * T);  // one-sided ASD of the noise [track/sqrt(Hz)]
  for (size_t k = 0; k < sp.frequency_hz.size(); ++k) {
    const double f = sp.frequency_hz[k];
    if (f < 100.0 || f > 10000.0) continue;
    const double g = sp.amplitude[k] / white;
    if (g > out.max_gain) {
      out.max_gain = g;
      out.frequency_hz = f;
    }
  }
  return out;
}

namespace {

std::string fmt(double v, int prec = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

Config with_key(const Config& base, const std::string& key, int value, const std::string& what) {
  YAML::Node n = YAML::Clone(base.node());
  n[key] = value;
  return Config(n, base.file() + " (" + what + ")", base.path());
}

Config with_peaks(const Config& base, const std::vector<double>& hz, const std::string& what) {
  YAML::Node n = YAML::Clone(base.node());
  YAML::Node list(YAML::NodeType::Sequence);
  for (double f : hz) list.push_back(f);
  n["peak_filter"]["peaks_hz"] = list;
  return Config(n, base.file() + " (" + what + ")", base.path());
}

constexpr int kSegment = 4096;  // Welch segment: 6.4 Hz resolution at 26.4 kHz

Series spectrum_series(const monitor::Spectrum& s, const std::string& label, bool cumulative) {
  Series out{label, {}, {}};
  for (size_t k = 1; k < s.frequency_hz.size(); ++k) {
    if (s.frequency_hz[k] < 50.0) continue;
    out.x.push_back(s.frequency_hz[k]);
    out.y.push_back(cumulative ? s.cumulative_3sigma[k] : s.amplitude[k]);
  }
  return out;
}

// Fig. 9: |S| measured as ASD(PES) / ASD(vibration) from the same run.
Series sensitivity_series(const FollowResult& r, const std::string& label) {
  const auto sp = monitor::welch_spectrum(r.pes, r.trace.sample_time_s, kSegment);
  const auto sv = monitor::welch_spectrum(r.vibration, r.trace.sample_time_s, kSegment);
  Series out{label, {}, {}};
  for (size_t k = 1; k < sp.frequency_hz.size(); ++k) {
    const double f = sp.frequency_hz[k];
    if (f < 100.0 || f > 6000.0 || sv.amplitude[k] <= 0.0) continue;
    out.x.push_back(f);
    out.y.push_back(20.0 * std::log10(sp.amplitude[k] / sv.amplitude[k]));
  }
  return out;
}

// The frequency where the PES is largest ("the peaks of Q_f are selected at the frequencies where PES is
// large", sec. 2.2): the bin of largest ASD in [300, 4000] Hz.
double pick_peak_hz(const monitor::Spectrum& s) {
  double best = 0.0, f = 0.0;
  for (size_t k = 0; k < s.frequency_hz.size(); ++k)
    if (s.frequency_hz[k] >= 300.0 && s.frequency_hz[k] <= 4000.0 && s.amplitude[k] > best) {
      best = s.amplitude[k];
      f = s.frequency_hz[k];
    }
  return f;
}

Config with_filter(const Config& base, double a, double b, double phase_deg, const std::vector<double>& hz,
                   const std::string& what) {
  YAML::Node n = YAML::Clone(base.node());
  n["peak_filter"]["a"] = a;
  n["peak_filter"]["b"] = b;
  n["peak_filter"]["phase_deg"] = phase_deg;
  return with_peaks(Config(n, base.file(), base.path()), hz, what);
}

double reduction_pct(double smc, double fssmc) { return 100.0 * (smc - fssmc) / smc; }

}  // namespace

json run_fssmc_experiment(const std::string& repo, const std::string& out_dir, std::ostream& log) {
  std::filesystem::create_directories(out_dir);
  const Config plant = Config::load_file(repo + "/config/plants/ieej_v1.yaml");
  const Config smc = Config::load_file(repo + "/config/controllers/smc.yaml");
  const Config fssmc = Config::load_file(repo + "/config/controllers/fssmc.yaml");
  const Config adaptive = Config::load_file(repo + "/config/controllers/fssmc_adaptive.yaml");
  const double paper_reduction[3] = {20.0, 26.0, 13.0};
  const double paper_smc[3] = {0.37447, std::nan(""), std::nan("")};
  const double paper_fssmc[3] = {0.31265, std::nan(""), std::nan("")};

  json rows = json::array(), extra = json::array();
  const Config& pf = fssmc.at("peak_filter");
  const double design_a = pf.number("a"), design_b = pf.number("b"), design_phase = pf.number("phase_deg", 0.0, Range{});
  // The paper's own peak form (20) (phase 0) at b/a = 2, its best in the design scan below (b/a = 3, 4
  // raise the set-3 PES further; b/a = 5 diverges on set 1).
  const double paper_form_b = 0.2;
  log << "FSSMC vs SMC on ieej_v1 (nominal), T = 3.7879e-5 s, control at T/2 through 4 notches; 2.0 s per run,\n"
         "first 0.05 s dropped; disturbances: audio vibration set + sensor noise 0.015 track + force noise 1e-4 A\n"
         "FSSMC: one peak at the largest bin of the SMC PES spectrum, a = "
      << design_a << ", b = " << design_b << ", phase " << design_phase
      << " deg (config/controllers/fssmc.yaml);\npaper form: the same peak with eq. (20) as printed (phase 0), a = "
      << design_a << ", b = " << paper_form_b << "\n\n";
  log << " vib | main peak | SMC 3sig | FSSMC 3sig | reduction [%] (paper) | peak ampl. red. [%] (paper) | paper form 3sig (red. [%])\n";
  std::vector<FollowResult> smc_runs, fssmc_runs;
  std::vector<double> picked(3, 0.0);
  for (int v = 1; v <= 3; ++v) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = 2.0;  // ~300 correlation times of the narrow-band vibration: 3-sigma to a few %
    FollowResult a = run_follow(plant, smc, o);
    const double f0 = vibration_main_peak_hz(v);
    const auto sa = monitor::welch_spectrum(a.pes, a.trace.sample_time_s, kSegment);
    picked[v - 1] = pick_peak_hz(sa);
    const Config fssmc_v = with_peaks(fssmc, {picked[v - 1]}, "peak from the SMC PES spectrum");
    FollowResult b = run_follow(plant, fssmc_v, o);
    const FollowResult c = run_follow(
        plant, with_filter(fssmc, design_a, paper_form_b, 0.0, {picked[v - 1]}, "paper form (20)"), o);
    const auto sb = monitor::welch_spectrum(b.pes, b.trace.sample_time_s, kSegment);
    const double pa = monitor::band_amplitude(sa, 0.95 * f0, 1.05 * f0);
    const double pb = monitor::band_amplitude(sb, 0.95 * f0, 1.05 * f0);
    const double red = reduction_pct(a.total_3sigma, b.total_3sigma);
    const double pred = reduction_pct(pa, pb);
    const double cred = reduction_pct(a.total_3sigma, c.total_3sigma);
    log << "  " << v << "  | " << std::setw(6) << fmt(f0, 0) << " Hz | " << std::setw(8) << fmt(a.total_3sigma, 4)
        << " | " << std::setw(10) << fmt(b.total_3sigma, 4) << " | " << std::setw(8) << fmt(red, 1) << " (~"
        << fmt(paper_reduction[v - 1], 0) << ")          | " << std::setw(8) << fmt(pred, 1) << " (~50)          | "
        << std::setw(8) << fmt(c.total_3sigma, 4) << " (" << fmt(cred, 1) << ")\n";
    rows.push_back({{"vibration", v}, {"smc_3sigma_track", a.total_3sigma}, {"fssmc_3sigma_track", b.total_3sigma},
                    {"reduction_pct", red}, {"peak_reduction_pct", pred}});
    extra.push_back({{"vibration", v}, {"main_peak_hz", f0}, {"fssmc_peak_hz_from_smc_pes", picked[v - 1]}, {"paper_reduction_pct", paper_reduction[v - 1]},
                     {"paper_smc_3sigma", std::isnan(paper_smc[v - 1]) ? json() : json(paper_smc[v - 1])},
                     {"paper_fssmc_3sigma", std::isnan(paper_fssmc[v - 1]) ? json() : json(paper_fssmc[v - 1])},
                     {"smc_peak_asd", pa}, {"fssmc_peak_asd", pb},
                     {"paper_form_fssmc_3sigma_track", c.finite ? json(c.total_3sigma) : json("diverged")},
                     {"paper_form_reduction_pct", c.finite ? json(cred) : json()}});
    // Figs. 6-8: PES spectrum and cumulative 3-sigma.
    PlotSpec amp{"PES amplitude spectrum, audio vibration " + std::to_string(v), "frequency [Hz]",
                 "ASD [track/sqrt(Hz)]", true, true, {spectrum_series(sa, "SMC", false), spectrum_series(sb, "FSSMC", false)}};
    PlotSpec cum{"cumulative 3-sigma: SMC " + fmt(a.total_3sigma, 4) + ", FSSMC " + fmt(b.total_3sigma, 4) + " track",
                 "frequency [Hz]", "3-sigma [track]", true, false,
                 {spectrum_series(sa, "SMC", true), spectrum_series(sb, "FSSMC", true)}};
    write_svg_panels(out_dir + "/fig" + std::to_string(5 + v) + "_pes_spectrum_vib" + std::to_string(v) + ".svg",
                     "PES with audio vibration " + std::to_string(v) + " (cf. paper Fig. " + std::to_string(5 + v) + ")",
                     {amp, cum});
    smc_runs.push_back(std::move(a));
    fssmc_runs.push_back(std::move(b));
  }
  log << "  FSSMC peak (picked from each SMC PES spectrum) [Hz]: " << fmt(picked[0], 1) << ", " << fmt(picked[1], 1) << ", "
      << fmt(picked[2], 1) << "\n";
  log << "  paper (Fig. 6, vibration 1): SMC 0.37447, FSSMC 0.31265 (~20 %); its PES unit is not stated\n";
  // The paper's own three-peak filter on this loop.
  json paper_filter;
  {
    const Config paper3 = with_filter(fssmc, 0.03, 3.0, 0.0, {900, 1170, 2500}, "paper three-peak a = 0.03, b = 3");
    auto model = plant::make_plant_model(plant);
    std::string verdict;
    try {
      controller::make_law(paper3, controller::LawContext(model->design_model()));
      verdict = "accepted";
    } catch (const ConfigError& e) {
      verdict = e.what();
    }
    log << "\n  paper's three-peak filter (a = 0.03, b = 3, 900/1170/2500 Hz, h2 = "
        << fssmc.number("h2") << " s): " << verdict << "\n";
    const Config b03 = with_filter(fssmc, 0.03, 0.3, 0.0, {900, 1170, 2500}, "three-peak a = 0.03, b = 0.3");
    json r3 = json::array();
    log << "  three-peak with b = 0.3 (surface check passes) on ieej_v1, total 3-sigma per vibration set:";
    for (int v = 1; v <= 3; ++v) {
      FollowOptions o;
      o.vibration = v;
      const FollowResult r = run_follow(plant, b03, o);
      log << " " << (r.finite ? fmt(r.total_3sigma, 4) : std::string("diverged"));
      r3.push_back(r.finite ? json(r.total_3sigma) : json("diverged"));
    }
    log << "\n";
    paper_filter = {{"a0.03_b3_check", verdict}, {"a0.03_b0.3_3sigma_track", r3}};
  }
  // Design scan behind config/controllers/fssmc.yaml: b (a fixed) and the peak's phase, on a tuning seed
  // other than the reported one; per set the PES reduction and the measured peak sensitivity with the peak
  // at that set's frequency. Refused designs (surface check (32)) and diverged loops are marked.
  constexpr uint64_t kTuningSeed = 7;
  constexpr double kSurfaceRootLimit = 0.98;  // a surface time constant under ~50 samples (1.9 ms)
  log << "\ndesign scan (seed " << kTuningSeed << ", 1.0 s runs, a = " << design_a
      << "): PES reduction vs SMC [%] per set, the worst measured peak sensitivity max|S| [dB] over the three\n"
         "  peaks, and the largest root magnitude of the sliding-surface polynomial (32) (refused at 1)\n";
  const PeakSensitivity smc_ms = measure_peak_sensitivity(plant, smc);
  log << "  SMC max|S| = " << fmt(smc_ms.db(), 1) << " dB at " << fmt(smc_ms.frequency_hz, 0) << " Hz\n";
  log << "     b | phase [deg] |  vib1   vib2   vib3 | max|S| [dB] | max |z| of (32)\n";
  const double T_ieej = plant.number("sample_time_s");  // the peak filter runs at the position sample rate
  const double h2 = fssmc.number("h2");
  json scan_rows = json::array();
  double best_reduction = -std::numeric_limits<double>::infinity(), best_b = 0.0, best_phase = 0.0;
  {
    double smc_tuning[3];
    for (int v = 1; v <= 3; ++v) {
      FollowOptions o;
      o.vibration = v;
      o.duration_s = 1.0;
      o.seed = kTuningSeed;
      smc_tuning[v - 1] = run_follow(plant, smc, o).total_3sigma;
    }
    for (double b : {0.2, 0.3, 0.4, 0.5, 0.6, 0.8}) {
      for (double phase : {0.0, 60.0, 90.0, 105.0, 120.0, 135.0, 150.0}) {
        json red = json::array();
        double worst_db = -std::numeric_limits<double>::infinity(), worst_root = 0.0;
        double worst_reduction = std::numeric_limits<double>::infinity();
        std::ostringstream line;
        for (int v = 1; v <= 3; ++v) {
          // Largest |z| of the sliding-surface polynomial (32): how close the surface is to refusal.
          const controller::PeakSpec spec{picked[v - 1], design_a, b, phase};
          controller::PeakFilter filter;
          filter.design(&spec, 1, T_ieej, false);
          worst_root = std::max(worst_root, controller::sliding_surface_roots_reference(filter, h2).worst);
          const Config cand = with_filter(fssmc, design_a, b, phase, {picked[v - 1]}, "design scan");
          FollowOptions o;
          o.vibration = v;
          o.duration_s = 1.0;
          o.seed = kTuningSeed;
          try {
            const FollowResult r = run_follow(plant, cand, o);
            const double x = r.finite ? reduction_pct(smc_tuning[v - 1], r.total_3sigma) : std::nan("");
            line << " " << std::setw(6) << (r.finite ? fmt(x, 1) : std::string("diverg"));
            red.push_back(r.finite ? json(x) : json("diverged"));
            worst_reduction = std::min(worst_reduction, r.finite ? x : -std::numeric_limits<double>::infinity());
            worst_db = std::max(worst_db, measure_peak_sensitivity(plant, cand).db());
          } catch (const ConfigError&) {
            line << " " << std::setw(6) << "refuse";
            red.push_back("refused");
            worst_reduction = -std::numeric_limits<double>::infinity();
            worst_db = std::numeric_limits<double>::infinity();
          }
        }
        const bool chosen = b == design_b && phase == design_phase;
        log << "  " << std::setw(4) << fmt(b, 2) << " | " << std::setw(11) << fmt(phase, 0) << " |" << line.str() << " | "
            << std::setw(8) << (std::isfinite(worst_db) ? fmt(worst_db, 1) : std::string("inf")) << "    | "
            << fmt(worst_root, 4) << (chosen ? "   <- fssmc.yaml" : "") << "\n";
        // The rule behind fssmc.yaml: the largest worst-set reduction among the designs whose measured peak
        // sensitivity is no higher than SMC's (a peak filter must not buy PES with margin) and whose surface
        // roots keep |z| <= kSurfaceRootLimit (the check (32) refuses at 1; near it the surface is slow and
        // a small change of peak or plant tips it over).
        if (worst_db <= smc_ms.db() && worst_root <= kSurfaceRootLimit && worst_reduction > best_reduction) {
          best_reduction = worst_reduction;
          best_b = b;
          best_phase = phase;
        }
        scan_rows.push_back({{"b", b}, {"phase_deg", phase}, {"reduction_pct", red}, {"surface_worst_root_abs", worst_root},
                             {"peak_sensitivity_db", std::isfinite(worst_db) ? json(worst_db) : json()}});
      }
    }
  }
  log << "  scan's pick (largest worst-set reduction with max|S| <= SMC's and max |z| <= " << kSurfaceRootLimit << "): b = " << fmt(best_b, 2) << ", phase "
      << fmt(best_phase, 0) << " deg"
      << (best_b == design_b && best_phase == design_phase ? " = config/controllers/fssmc.yaml\n"
                                                            : "; config/controllers/fssmc.yaml DIFFERS\n");
  const json design_scan = {{"tuning_seed", kTuningSeed}, {"pick", {{"b", best_b}, {"phase_deg", best_phase}}}, {"a", design_a}, {"smc_peak_sensitivity_db", smc_ms.db()},
                            {"smc_peak_sensitivity_hz", smc_ms.frequency_hz}, {"rows", scan_rows}};

  // Fig. 9: measured sensitivity from vibration 3 to PES.
  write_svg_plot(out_dir + "/fig9_sensitivity_vib3.svg",
                 PlotSpec{"measured |S| from audio vibration 3 to PES (cf. paper Fig. 9)", "frequency [Hz]",
                          "|PES / vibration| [dB]", true, false,
                          {sensitivity_series(smc_runs[2], "SMC"), sensitivity_series(fssmc_runs[2], "FSSMC")}});

  // Beyond the paper: the adaptive FSSMC against fixed peaks (the paper's 900/1170/2500 and the set's own).
  log << "\nadaptive FSSMC (peaks identified online from the PES, 2.0 s run, metrics over the last 1.5 s)\n";
  log << " vib | SMC 3sig | FSSMC picked peak | FSSMC known peak  | adaptive | identified peaks [Hz] | retunes (refused)\n";
  json adaptive_rows = json::array();
  const std::vector<std::vector<double>> known = {{1200}, {900}, {2500}};  // the presets' main peaks
  for (int v = 1; v <= 3; ++v) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = 2.0;
    o.drop_s = 0.5;
    const FollowResult a = run_follow(plant, smc, o);
    const FollowResult b = run_follow(plant, with_peaks(fssmc, {picked[v - 1]}, "picked peak"), o);
    const FollowResult c = run_follow(plant, with_peaks(fssmc, known[v - 1], "known peaks"), o);
    // The adaptive law itself, to read its identifier and retune log after the run.
    auto model = plant::make_plant_model(plant);
    const plant::PlantInfo info = model->info();
    auto law = controller::make_fssmc(adaptive, controller::LawContext(model->design_model()));
    std::ostringstream d;
    d << "sensor_noise_sigma: " << o.sensor_noise_sigma << "\nforce_noise_sigma: " << o.force_noise_sigma
      << "\naudio_vibration: { preset: " << v << " }\n";
    plant::PlantEmulator em(std::move(model), plant::make_disturbances(Config::parse(d.str(), "adaptive"), info, o.seed));
    const refgen::StepPlanner planner;
    const int64_t n = static_cast<int64_t>(std::llround(o.duration_s / info.sample_time_s));
    const Trace t = run_lockstep(em, *law, planner, 0.0, {}, n);
    std::vector<double> pes(t.measured.begin() + static_cast<long>(std::llround(o.drop_s / info.sample_time_s)), t.measured.end());
    double mean = 0.0, var = 0.0;
    for (double x : pes) mean += x;
    mean /= static_cast<double>(pes.size());
    for (double x : pes) var += (x - mean) * (x - mean);
    const double ad3 = 3.0 * std::sqrt(var / static_cast<double>(pes.size() - 1));
    std::vector<double> found;
    for (int j = 0; j < law->filter().peaks(); ++j) found.push_back(law->filter().peak(j).frequency_hz);
    std::ostringstream fs;
    for (double f : found) fs << fmt(f, 0) << " ";
    log << "  " << v << "  | " << std::setw(8) << fmt(a.total_3sigma, 4) << " | " << std::setw(17) << fmt(b.total_3sigma, 4)
        << " | " << std::setw(17) << fmt(c.total_3sigma, 4) << " | " << std::setw(8) << fmt(ad3, 4) << " | "
        << std::setw(21) << fs.str() << " | " << law->retunes() << " (" << law->refused_retunes() << ")\n";
    json events = json::array();
    for (int i = 0; i < law->retune_log_size(); ++i) {
      const auto& ev = law->retune_log(i);
      events.push_back({{"t_s", ev.seq * info.sample_time_s}, {"accepted", ev.accepted},
                        {"peaks_hz", std::vector<double>(ev.frequency_hz.begin(), ev.frequency_hz.begin() + ev.peaks)},
                        {"worst_root_abs", ev.worst_root}});
    }
    adaptive_rows.push_back({{"vibration", v}, {"smc_3sigma_track", a.total_3sigma},
                             {"fssmc_picked_peak_3sigma_track", b.total_3sigma},
                             {"fssmc_known_peaks_3sigma_track", c.total_3sigma}, {"known_peaks_hz", known[v - 1]},
                             {"adaptive_3sigma_track", ad3}, {"identified_peaks_hz", found},
                             {"retunes", law->retunes()}, {"refused_retunes", law->refused_retunes()},
                             {"retune_log", events}});
  }

  // Beyond the paper: the 30 plant variations, each vibration set, 0.3 s per run.
  log << "\n30 plant variations (ieej_v1 variation_case 1..30), 0.5 s per run: total PES 3-sigma [track]\n";
  log << " case | vib1 SMC  FSSMC | vib2 SMC  FSSMC | vib3 SMC  FSSMC\n";
  json var_rows = json::array();
  int fssmc_better = 0, total = 0, unstable_smc = 0, unstable_fssmc = 0;
  for (int c = 1; c <= 30; ++c) {
    const Config pc = with_key(plant, "variation_case", c, "case " + std::to_string(c));
    json row = {{"case", c}};
    log << "  " << std::setw(3) << c << " |";
    for (int v = 1; v <= 3; ++v) {
      FollowOptions o;
      o.vibration = v;
      o.duration_s = 0.5;
      const FollowResult a = run_follow(pc, smc, o);
      const FollowResult b = run_follow(pc, with_peaks(fssmc, {picked[v - 1]}, "picked peak"), o);
      row["vib" + std::to_string(v)] = {{"smc_3sigma_track", a.finite ? json(a.total_3sigma) : json()},
                                        {"fssmc_3sigma_track", b.finite ? json(b.total_3sigma) : json()}};
      unstable_smc += !a.finite;
      unstable_fssmc += !b.finite;
      if (a.finite && b.finite) {
        ++total;
        fssmc_better += b.total_3sigma < a.total_3sigma;
      }
      log << " " << std::setw(7) << (a.finite ? fmt(a.total_3sigma, 4) : "unstab") << " " << std::setw(6)
          << (b.finite ? fmt(b.total_3sigma, 4) : "unstab") << " |";
    }
    log << "\n";
    var_rows.push_back(row);
  }
  log << "  FSSMC lower than SMC in " << fssmc_better << " of " << total << " stable (case, vibration) pairs; diverged: SMC "
      << unstable_smc << ", FSSMC " << unstable_fssmc << "\n";

  json out = {{"rows", rows},
              {"paper", extra},
              {"paper_filter", paper_filter},
              {"design_scan", design_scan},
              {"adaptive", adaptive_rows},
              {"variations", {{"rows", var_rows}, {"fssmc_better", fssmc_better}, {"pairs", total},
                              {"diverged_smc", unstable_smc}, {"diverged_fssmc", unstable_fssmc}}}};
  std::ofstream f(out_dir + "/reproduce_fssmc.json");
  if (!f) throw std::runtime_error("cannot write " + out_dir + "/reproduce_fssmc.json");
  f << out.dump(2) << "\n";
  log << "\nwrote " << out_dir << "/reproduce_fssmc.json and fig6..fig9 SVGs\n";
  return out;
}

}  // namespace hddservo::experiments
