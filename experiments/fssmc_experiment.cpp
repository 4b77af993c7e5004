#include "experiments/fssmc_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/plot.hpp"
#include "common/progress.hpp"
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
    case 1:
      return 1200.0;
    case 2:
      return 900.0;
    case 3:
      return 2500.0;
    default:
      throw std::invalid_argument("vibration preset must be 1, 2 or 3");
  }
}

FollowResult run_follow(const Config& plant_config, const Config& law_config,
                        const FollowOptions& o) {
  auto model = plant::make_plant_model(plant_config);
  const plant::PlantInfo info = model->info();
  auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  std::ostringstream d;
  d << "sensor_noise_sigma: " << o.sensor_noise_sigma
    << "\nforce_noise_sigma: " << o.force_noise_sigma << "\n";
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

PeakSensitivity measure_peak_sensitivity(const Config& plant_config, const Config& law_config,
                                         uint64_t seed, double duration_s) {
  FollowOptions o;
  o.vibration = 0;
  o.duration_s = duration_s;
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
  const double white =
      o.sensor_noise_sigma * std::sqrt(2.0 * T);  // one-sided ASD of the noise [track/sqrt(Hz)]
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

// The frequency where the PES is largest ("the peaks of Q_f are selected at the frequencies where
// PES is large", sec. 2.2): the bin of largest ASD in [300, 4000] Hz.
double pick_peak_hz(const monitor::Spectrum& s) {
  double best = 0.0, f = 0.0;
  for (size_t k = 0; k < s.frequency_hz.size(); ++k)
    if (s.frequency_hz[k] >= 300.0 && s.frequency_hz[k] <= 4000.0 && s.amplitude[k] > best) {
      best = s.amplitude[k];
      f = s.frequency_hz[k];
    }
  return f;
}

Config with_filter(const Config& base, double a, double b, double phase_deg,
                   const std::vector<double>& hz, const std::string& what) {
  YAML::Node n = YAML::Clone(base.node());
  n["peak_filter"]["a"] = a;
  n["peak_filter"]["b"] = b;
  n["peak_filter"]["phase_deg"] = phase_deg;
  return with_peaks(Config(n, base.file(), base.path()), hz, what);
}

double reduction_pct(double smc, double fssmc) { return 100.0 * (smc - fssmc) / smc; }

// The configs the experiment runs (config/plants, config/controllers).
struct FssmcConfigs {
  Config plant;     // ieej_v1.yaml: the IEEJ benchmark plant, nominal, 26.4 kHz, Tu = T / 2
  Config smc;       // smc.yaml: eqs. (2), (8)-(9) with Q_f = 1
  Config fssmc;     // fssmc.yaml: the frequency-shaped surface (19)-(20) with our peak design
  Config adaptive;  // fssmc_adaptive.yaml: peaks identified online from the PES
  FssmcExperimentOptions run;  // run lengths, scan grid, variation cases
};

// The peak filter of fssmc.yaml: a, b of eq. (20) and the phase rotation [deg] of our design.
struct PeakDesign {
  double a = 0.0, b = 0.0, phase_deg = 0.0;
};

// The paper's own peak form (20) (phase 0) at b/a = 2, its best in the design scan below (b/a = 3,
// 4 raise the set-3 PES further; b/a = 5 diverges on set 1).
constexpr double kPaperFormB = 0.2;

// The paper's total-PES reductions per vibration set [%] and its Fig. 6 3-sigma values (set 1 only;
// the paper's PES unit is not stated).
constexpr double kPaperReduction[3] = {20.0, 26.0, 13.0};
const double kPaperSmc[3] = {0.37447, std::nan(""), std::nan("")};
const double kPaperFssmc[3] = {0.31265, std::nan(""), std::nan("")};

// The per-set comparison's results: JSON rows and paper columns, the runs behind Fig. 9, and the
// FSSMC peak picked from each set's SMC PES spectrum [Hz].
struct SetComparison {
  json rows = json::array(), paper = json::array();
  std::vector<FollowResult> smc_runs, fssmc_runs;
  std::vector<double> picked = std::vector<double>(3, 0.0);
};

void print_comparison_header(const FssmcConfigs& c, const PeakDesign& d, std::ostream& log) {
  log << "FSSMC vs SMC on ieej_v1 (nominal), T = 3.7879e-5 s, control at T/2 through 4 notches; "
      << c.run.comparison_s
      << " s per run,\n"
         "first 0.05 s dropped; disturbances: audio vibration set + sensor noise 0.015 track + "
         "force noise "
         "1e-4 A\n"
         "FSSMC: one peak at the largest bin of the SMC PES spectrum, a = "
      << d.a << ", b = " << d.b << ", phase " << d.phase_deg
      << " deg (config/controllers/fssmc.yaml);\npaper form: the same peak with eq. (20) as "
         "printed "
         "(phase 0), a = "
      << d.a << ", b = " << kPaperFormB << "\n\n";
  log << " vib | main peak | SMC 3sig | FSSMC 3sig | reduction [%] (paper) | peak ampl. red. [%] "
         "(paper) "
         "| paper form 3sig (red. [%])\n";
}

// Figs. 6-8 for set v: PES amplitude spectrum [track/sqrt(Hz)] and cumulative 3-sigma [track] of
// SMC and FSSMC, DIR/fig(5+v)_pes_spectrum_vib(v).svg.
void plot_pes_spectra(const std::string& out_dir, int v, const monitor::Spectrum& sa,
                      const monitor::Spectrum& sb, const FollowResult& a, const FollowResult& b) {
  PlotSpec amp{"PES amplitude spectrum, audio vibration " + std::to_string(v),
               "frequency [Hz]",
               "ASD [track/sqrt(Hz)]",
               true,
               true,
               {spectrum_series(sa, "SMC", false), spectrum_series(sb, "FSSMC", false)}};
  PlotSpec cum{"cumulative 3-sigma: SMC " + fmt(a.total_3sigma, 4) + ", FSSMC " +
                   fmt(b.total_3sigma, 4) + " track",
               "frequency [Hz]",
               "3-sigma [track]",
               true,
               false,
               {spectrum_series(sa, "SMC", true), spectrum_series(sb, "FSSMC", true)}};
  write_svg_panels(
      out_dir + "/fig" + std::to_string(5 + v) + "_pes_spectrum_vib" + std::to_string(v) + ".svg",
      "PES with audio vibration " + std::to_string(v) + " (cf. paper Fig. " +
          std::to_string(5 + v) + ")",
      {amp, cum});
}

// One vibration set (2 s runs): SMC, FSSMC with the peak at the largest bin of the SMC PES
// spectrum, and the paper's form (20); total 3-sigma [track] and its reduction [%] beside the
// paper's, the PES amplitude reduction at the set's main peak (+-5 %) [%] (paper ~50 %); Figs. 6-8.
void compare_set(const FssmcConfigs& c, const PeakDesign& d, int v, const std::string& out_dir,
                 SetComparison& cmp, std::ostream& log) {
  FollowOptions o;
  o.vibration = v;
  o.duration_s = c.run.comparison_s;  // 2 s: ~300 correlation times of the narrow-band vibration,
                                      // 3-sigma to a few %
  FollowResult a = run_follow(c.plant, c.smc, o);
  const double f0 = vibration_main_peak_hz(v);
  const auto sa = monitor::welch_spectrum(a.pes, a.trace.sample_time_s, kSegment);
  const double picked = cmp.picked[v - 1] = pick_peak_hz(sa);
  const Config fssmc_v = with_peaks(c.fssmc, {picked}, "peak from the SMC PES spectrum");
  FollowResult b = run_follow(c.plant, fssmc_v, o);
  const FollowResult pf = run_follow(
      c.plant, with_filter(c.fssmc, d.a, kPaperFormB, 0.0, {picked}, "paper form (20)"), o);
  const auto sb = monitor::welch_spectrum(b.pes, b.trace.sample_time_s, kSegment);
  const double pa = monitor::band_amplitude(sa, 0.95 * f0, 1.05 * f0);
  const double pb = monitor::band_amplitude(sb, 0.95 * f0, 1.05 * f0);
  const double red = reduction_pct(a.total_3sigma, b.total_3sigma);
  const double pred = reduction_pct(pa, pb);
  const double cred = reduction_pct(a.total_3sigma, pf.total_3sigma);
  log << "  " << v << "  | " << std::setw(6) << fmt(f0, 0) << " Hz | " << std::setw(8)
      << fmt(a.total_3sigma, 4) << " | " << std::setw(10) << fmt(b.total_3sigma, 4) << " | "
      << std::setw(8) << fmt(red, 1) << " (~" << fmt(kPaperReduction[v - 1], 0) << ")          | "
      << std::setw(8) << fmt(pred, 1) << " (~50)          | " << std::setw(8)
      << fmt(pf.total_3sigma, 4) << " (" << fmt(cred, 1) << ")\n";
  cmp.rows.push_back({{"vibration", v},
                      {"smc_3sigma_track", a.total_3sigma},
                      {"fssmc_3sigma_track", b.total_3sigma},
                      {"reduction_pct", red},
                      {"peak_reduction_pct", pred}});
  const auto paper_or_null = [](double x) { return std::isnan(x) ? json() : json(x); };
  cmp.paper.push_back(
      {{"vibration", v},
       {"main_peak_hz", f0},
       {"fssmc_peak_hz_from_smc_pes", picked},
       {"paper_reduction_pct", kPaperReduction[v - 1]},
       {"paper_smc_3sigma", paper_or_null(kPaperSmc[v - 1])},
       {"paper_fssmc_3sigma", paper_or_null(kPaperFssmc[v - 1])},
       {"smc_peak_asd", pa},
       {"fssmc_peak_asd", pb},
       {"paper_form_fssmc_3sigma_track", pf.finite ? json(pf.total_3sigma) : json("diverged")},
       {"paper_form_reduction_pct", pf.finite ? json(cred) : json()}});
  plot_pes_spectra(out_dir, v, sa, sb, a, b);
  cmp.smc_runs.push_back(std::move(a));
  cmp.fssmc_runs.push_back(std::move(b));
}

// The paper's comparison over the three audio-vibration sets (Figs. 6-8 and the reductions of Sec.
// 5).
SetComparison compare_sets(const FssmcConfigs& c, const PeakDesign& d, const std::string& out_dir,
                           std::ostream& log) {
  print_comparison_header(c, d, log);
  SetComparison cmp;
  for (int v = 1; v <= 3; ++v) compare_set(c, d, v, out_dir, cmp, log);
  log << "  FSSMC peak (picked from each SMC PES spectrum) [Hz]: " << fmt(cmp.picked[0], 1) << ", "
      << fmt(cmp.picked[1], 1) << ", " << fmt(cmp.picked[2], 1) << "\n";
  log << "  paper (Fig. 6, vibration 1): SMC 0.37447, FSSMC 0.31265 (~20 %); its PES unit is not "
         "stated\n";
  return cmp;
}

// The paper's own three-peak filter (a = 0.03, b = 3, 900/1170/2500 Hz) on this loop: whether the
// surface check (32) accepts it, and with b = 0.3 the total 3-sigma [track] per vibration set.
json paper_three_peak_filter(const FssmcConfigs& c, std::ostream& log) {
  const Config paper3 =
      with_filter(c.fssmc, 0.03, 3.0, 0.0, {900, 1170, 2500}, "paper three-peak a = 0.03, b = 3");
  auto model = plant::make_plant_model(c.plant);
  std::string verdict;
  try {
    controller::make_law(paper3, controller::LawContext(model->design_model()));
    verdict = "accepted";
  } catch (const ConfigError& e) {
    verdict = e.what();
  }
  log << "\n  paper's three-peak filter (a = 0.03, b = 3, 900/1170/2500 Hz, h2 = "
      << c.fssmc.number("h2") << " s): " << verdict << "\n";
  const Config b03 =
      with_filter(c.fssmc, 0.03, 0.3, 0.0, {900, 1170, 2500}, "three-peak a = 0.03, b = 0.3");
  json r3 = json::array();
  log << "  three-peak with b = 0.3 (surface check passes) on ieej_v1, total 3-sigma per vibration "
         "set:";
  for (int v = 1; v <= 3; ++v) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = c.run.three_peak_s;
    const FollowResult r = run_follow(c.plant, b03, o);
    log << " " << (r.finite ? fmt(r.total_3sigma, 4) : std::string("diverged"));
    r3.push_back(r.finite ? json(r.total_3sigma) : json("diverged"));
  }
  log << "\n";
  return {{"a0.03_b3_check", verdict}, {"a0.03_b0.3_3sigma_track", r3}};
}

// The design scan runs on a tuning seed other than the reported one, 1.0 s per run.
constexpr uint64_t kTuningSeed = 7;
constexpr double kSurfaceRootLimit = 0.98;  // a surface time constant under ~50 samples (1.9 ms)

FollowOptions tuning_options(const FssmcConfigs& c, int v) {
  FollowOptions o;
  o.vibration = v;
  o.duration_s = c.run.tuning_s;
  o.seed = kTuningSeed;
  return o;
}

// One design (b, phase) of the scan over the three sets, each with the peak at that set's picked
// frequency: PES reduction vs SMC per set [%], the worst over the sets, the worst measured peak
// sensitivity max|S| [dB] and the largest root magnitude of the sliding-surface polynomial (32).
struct ScanDesign {
  json reduction = json::array();
  std::string cells;  // the printed reductions
  double worst_db = -std::numeric_limits<double>::infinity(), worst_root = 0.0;
  double worst_reduction = std::numeric_limits<double>::infinity();
};

ScanDesign scan_design(const FssmcConfigs& c, const PeakDesign& d,
                       const std::vector<double>& picked, const double smc_tuning[3], double b,
                       double phase) {
  const double T_ieej = c.plant.number("sample_time_s");  // the peak filter runs at the PES rate
  const double h2 = c.fssmc.number("h2");
  ScanDesign s;
  std::ostringstream line;
  for (int v = 1; v <= 3; ++v) {
    // Largest |z| of the sliding-surface polynomial (32): how close the surface is to refusal.
    const controller::PeakSpec spec{picked[v - 1], d.a, b, phase};
    controller::PeakFilter filter;
    filter.design(&spec, 1, T_ieej, false);
    s.worst_root =
        std::max(s.worst_root, controller::sliding_surface_roots_reference(filter, h2).worst);
    const Config cand = with_filter(c.fssmc, d.a, b, phase, {picked[v - 1]}, "design scan");
    try {
      const FollowResult r = run_follow(c.plant, cand, tuning_options(c, v));
      const double x = r.finite ? reduction_pct(smc_tuning[v - 1], r.total_3sigma) : std::nan("");
      line << " " << std::setw(6) << (r.finite ? fmt(x, 1) : std::string("diverg"));
      s.reduction.push_back(r.finite ? json(x) : json("diverged"));
      s.worst_reduction =
          std::min(s.worst_reduction, r.finite ? x : -std::numeric_limits<double>::infinity());
      s.worst_db = std::max(s.worst_db,
                            measure_peak_sensitivity(c.plant, cand, 11, c.run.sensitivity_s).db());
    } catch (const ConfigError&) {
      line << " " << std::setw(6) << "refuse";
      s.reduction.push_back("refused");
      s.worst_reduction = -std::numeric_limits<double>::infinity();
      s.worst_db = std::numeric_limits<double>::infinity();
    }
  }
  s.cells = line.str();
  return s;
}

// Design scan behind config/controllers/fssmc.yaml: b (a fixed) x the peak's phase [deg], on the
// tuning seed; per set the PES reduction and the measured peak sensitivity with the peak at that
// set's frequency. Refused designs (surface check (32)) and diverged loops are marked. Returns the
// scan and its pick as JSON.
json design_scan(const FssmcConfigs& c, const PeakDesign& d, const std::vector<double>& picked,
                 std::ostream& log) {
  log << "\ndesign scan (seed " << kTuningSeed << ", " << c.run.tuning_s << " s runs, a = " << d.a
      << "): PES reduction vs SMC [%] per set, the worst measured peak sensitivity max|S| [dB] "
         "over the "
         "three\n"
         "  peaks, and the largest root magnitude of the sliding-surface polynomial (32) (refused "
         "at 1)\n";
  const PeakSensitivity smc_ms = measure_peak_sensitivity(c.plant, c.smc, 11, c.run.sensitivity_s);
  log << "  SMC max|S| = " << fmt(smc_ms.db(), 1) << " dB at " << fmt(smc_ms.frequency_hz, 0)
      << " Hz\n";
  log << "     b | phase [deg] |  vib1   vib2   vib3 | max|S| [dB] | max |z| of (32)\n";
  json scan_rows = json::array();
  double best_reduction = -std::numeric_limits<double>::infinity(), best_b = 0.0, best_phase = 0.0;
  double smc_tuning[3];
  for (int v = 1; v <= 3; ++v)
    smc_tuning[v - 1] = run_follow(c.plant, c.smc, tuning_options(c, v)).total_3sigma;
  Progress progress("FSSMC design scan",
                    static_cast<int64_t>(c.run.scan_b.size() * c.run.scan_phase_deg.size()));
  int64_t scanned = 0;
  for (double b : c.run.scan_b) {
    for (double phase : c.run.scan_phase_deg) {
      const ScanDesign s = scan_design(c, d, picked, smc_tuning, b, phase);
      progress.update(++scanned, "b " + fmt(b, 2) + ", phase " + fmt(phase, 0) + " deg");
      const bool chosen = b == d.b && phase == d.phase_deg;
      log << "  " << std::setw(4) << fmt(b, 2) << " | " << std::setw(11) << fmt(phase, 0) << " |"
          << s.cells << " | " << std::setw(8)
          << (std::isfinite(s.worst_db) ? fmt(s.worst_db, 1) : std::string("inf")) << "    | "
          << fmt(s.worst_root, 4) << (chosen ? "   <- fssmc.yaml" : "") << "\n";
      // The rule behind fssmc.yaml: the largest worst-set reduction among the designs whose
      // measured peak sensitivity is no higher than SMC's (a peak filter must not buy PES with
      // margin) and whose surface roots keep |z| <= kSurfaceRootLimit (the check (32) refuses at 1;
      // near it the surface is slow and a small change of peak or plant tips it over).
      if (s.worst_db <= smc_ms.db() && s.worst_root <= kSurfaceRootLimit &&
          s.worst_reduction > best_reduction) {
        best_reduction = s.worst_reduction;
        best_b = b;
        best_phase = phase;
      }
      scan_rows.push_back(
          {{"b", b},
           {"phase_deg", phase},
           {"reduction_pct", s.reduction},
           {"surface_worst_root_abs", s.worst_root},
           {"peak_sensitivity_db", std::isfinite(s.worst_db) ? json(s.worst_db) : json()}});
    }
  }
  progress.finish();
  log << "  scan's pick (largest worst-set reduction with max|S| <= SMC's and max |z| <= "
      << kSurfaceRootLimit << "): b = " << fmt(best_b, 2) << ", phase " << fmt(best_phase, 0)
      << " deg"
      << (best_b == d.b && best_phase == d.phase_deg ? " = config/controllers/fssmc.yaml\n"
                                                     : "; config/controllers/fssmc.yaml DIFFERS\n");
  return {{"tuning_seed", kTuningSeed},
          {"pick", {{"b", best_b}, {"phase_deg", best_phase}}},
          {"a", d.a},
          {"smc_peak_sensitivity_db", smc_ms.db()},
          {"smc_peak_sensitivity_hz", smc_ms.frequency_hz},
          {"rows", scan_rows}};
}

// Fig. 9: measured sensitivity |PES / vibration| [dB] from audio vibration 3 to PES, SMC and FSSMC.
void plot_fig9(const std::string& out_dir, const SetComparison& cmp) {
  write_svg_plot(out_dir + "/fig9_sensitivity_vib3.svg",
                 PlotSpec{"measured |S| from audio vibration 3 to PES (cf. paper Fig. 9)",
                          "frequency [Hz]",
                          "|PES / vibration| [dB]",
                          true,
                          false,
                          {sensitivity_series(cmp.smc_runs[2], "SMC"),
                           sensitivity_series(cmp.fssmc_runs[2], "FSSMC")}});
}

// The adaptive FSSMC's own run (the law kept to read its identifier and retune log afterwards).
struct AdaptiveRun {
  std::unique_ptr<controller::FssmcLaw> law;
  double total_3sigma = 0.0;  // 3 std of the measured position after the drop [track]
  double sample_time_s = 0.0;
};

AdaptiveRun run_adaptive(const FssmcConfigs& c, const FollowOptions& o, int v) {
  auto model = plant::make_plant_model(c.plant);
  const plant::PlantInfo info = model->info();
  AdaptiveRun r;
  r.law = controller::make_fssmc(c.adaptive, controller::LawContext(model->design_model()));
  r.sample_time_s = info.sample_time_s;
  std::ostringstream d;
  d << "sensor_noise_sigma: " << o.sensor_noise_sigma
    << "\nforce_noise_sigma: " << o.force_noise_sigma << "\naudio_vibration: { preset: " << v
    << " }\n";
  plant::PlantEmulator em(
      std::move(model), plant::make_disturbances(Config::parse(d.str(), "adaptive"), info, o.seed));
  const refgen::StepPlanner planner;
  const int64_t n = static_cast<int64_t>(std::llround(o.duration_s / info.sample_time_s));
  const Trace t = run_lockstep(em, *r.law, planner, 0.0, {}, n);
  std::vector<double> pes(
      t.measured.begin() + static_cast<long>(std::llround(o.drop_s / info.sample_time_s)),
      t.measured.end());
  double mean = 0.0, var = 0.0;
  for (double x : pes) mean += x;
  mean /= static_cast<double>(pes.size());
  for (double x : pes) var += (x - mean) * (x - mean);
  r.total_3sigma = 3.0 * std::sqrt(var / static_cast<double>(pes.size() - 1));
  return r;
}

// Beyond the paper, one set (2.0 s, metrics over the last 1.5 s): SMC, FSSMC at the picked peak,
// FSSMC at the preset's known main peak, and the adaptive FSSMC: total 3-sigma [track], identified
// peaks [Hz], retunes (accepted, refused) and the retune log.
json adaptive_set(const FssmcConfigs& c, const std::vector<double>& picked, int v,
                  std::ostream& log) {
  const std::vector<std::vector<double>> known = {
      {1200}, {900}, {2500}};  // the presets' main peaks
  FollowOptions o;
  o.vibration = v;
  o.duration_s = c.run.adaptive_s;
  o.drop_s = c.run.adaptive_drop_s;
  const FollowResult a = run_follow(c.plant, c.smc, o);
  const FollowResult b =
      run_follow(c.plant, with_peaks(c.fssmc, {picked[v - 1]}, "picked peak"), o);
  const FollowResult k = run_follow(c.plant, with_peaks(c.fssmc, known[v - 1], "known peaks"), o);
  const AdaptiveRun ad = run_adaptive(c, o, v);
  const controller::FssmcLaw& law = *ad.law;
  std::vector<double> found;
  for (int j = 0; j < law.filter().peaks(); ++j) found.push_back(law.filter().peak(j).frequency_hz);
  std::ostringstream fs;
  for (double f : found) fs << fmt(f, 0) << " ";
  log << "  " << v << "  | " << std::setw(8) << fmt(a.total_3sigma, 4) << " | " << std::setw(17)
      << fmt(b.total_3sigma, 4) << " | " << std::setw(17) << fmt(k.total_3sigma, 4) << " | "
      << std::setw(8) << fmt(ad.total_3sigma, 4) << " | " << std::setw(21) << fs.str() << " | "
      << law.retunes() << " (" << law.refused_retunes() << ")\n";
  json events = json::array();
  for (int i = 0; i < law.retune_log_size(); ++i) {
    const auto& ev = law.retune_log(i);
    events.push_back({{"t_s", ev.seq * ad.sample_time_s},
                      {"accepted", ev.accepted},
                      {"peaks_hz", std::vector<double>(ev.frequency_hz.begin(),
                                                       ev.frequency_hz.begin() + ev.peaks)},
                      {"worst_root_abs", ev.worst_root}});
  }
  return {{"vibration", v},
          {"smc_3sigma_track", a.total_3sigma},
          {"fssmc_picked_peak_3sigma_track", b.total_3sigma},
          {"fssmc_known_peaks_3sigma_track", k.total_3sigma},
          {"known_peaks_hz", known[v - 1]},
          {"adaptive_3sigma_track", ad.total_3sigma},
          {"identified_peaks_hz", found},
          {"retunes", law.retunes()},
          {"refused_retunes", law.refused_retunes()},
          {"retune_log", events}};
}

// Beyond the paper: the adaptive FSSMC (peaks identified online) against fixed, known peaks.
json adaptive_comparison(const FssmcConfigs& c, const std::vector<double>& picked,
                         std::ostream& log) {
  log << "\nadaptive FSSMC (peaks identified online from the PES, " << c.run.adaptive_s
      << " s run, metrics over the last " << c.run.adaptive_s - c.run.adaptive_drop_s << " s)\n";
  log << " vib | SMC 3sig | FSSMC picked peak | FSSMC known peak  | adaptive | identified peaks "
         "[Hz] | "
         "retunes (refused)\n";
  json rows = json::array();
  for (int v = 1; v <= 3; ++v) rows.push_back(adaptive_set(c, picked, v, log));
  return rows;
}

// The robustness count over the benchmark's 30 plant variations.
struct VariationCount {
  int fssmc_better = 0, pairs = 0, unstable_smc = 0, unstable_fssmc = 0;
};

// One variation case: SMC and FSSMC (picked peaks) per vibration set, 0.5 s runs, total 3-sigma
// [track] (null when the loop diverges).
json variation_case(const FssmcConfigs& c, const std::vector<double>& picked, int k,
                    VariationCount& count, std::ostream& log) {
  const Config pc = with_key(c.plant, "variation_case", k, "case " + std::to_string(k));
  json row = {{"case", k}};
  log << "  " << std::setw(3) << k << " |";
  for (int v = 1; v <= 3; ++v) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = c.run.variation_s;
    const FollowResult a = run_follow(pc, c.smc, o);
    const FollowResult b = run_follow(pc, with_peaks(c.fssmc, {picked[v - 1]}, "picked peak"), o);
    row["vib" + std::to_string(v)] = {
        {"smc_3sigma_track", a.finite ? json(a.total_3sigma) : json()},
        {"fssmc_3sigma_track", b.finite ? json(b.total_3sigma) : json()}};
    count.unstable_smc += !a.finite;
    count.unstable_fssmc += !b.finite;
    if (a.finite && b.finite) {
      ++count.pairs;
      count.fssmc_better += b.total_3sigma < a.total_3sigma;
    }
    log << " " << std::setw(7) << (a.finite ? fmt(a.total_3sigma, 4) : "unstab") << " "
        << std::setw(6) << (b.finite ? fmt(b.total_3sigma, 4) : "unstab") << " |";
  }
  log << "\n";
  return row;
}

// Beyond the paper: both laws over the benchmark's 30 plant variations (ieej_v1 variation_case
// 1..30) and each vibration set; how often FSSMC's PES is lower, and how many loops diverge.
json variations_check(const FssmcConfigs& c, const std::vector<double>& picked, std::ostream& log) {
  log << "\n"
      << c.run.variation_cases << " plant variations (ieej_v1 variation_case 1.."
      << c.run.variation_cases << "), " << c.run.variation_s
      << " s per run: total PES 3-sigma [track]\n";
  log << " case | vib1 SMC  FSSMC | vib2 SMC  FSSMC | vib3 SMC  FSSMC\n";
  json rows = json::array();
  VariationCount n;
  Progress progress("FSSMC plant variations", c.run.variation_cases);
  for (int k = 1; k <= c.run.variation_cases; ++k) {
    rows.push_back(variation_case(c, picked, k, n, log));
    progress.update(k, "case " + std::to_string(k));
  }
  progress.finish();
  log << "  FSSMC lower than SMC in " << n.fssmc_better << " of " << n.pairs
      << " stable (case, vibration) pairs; diverged: SMC " << n.unstable_smc << ", FSSMC "
      << n.unstable_fssmc << "\n";
  return {{"rows", rows},
          {"fssmc_better", n.fssmc_better},
          {"pairs", n.pairs},
          {"diverged_smc", n.unstable_smc},
          {"diverged_fssmc", n.unstable_fssmc}};
}

// Writes DIR/reproduce_fssmc.json (2-space indented) and says so in the log.
void write_fssmc_json(const std::string& out_dir, const json& out, std::ostream& log) {
  std::ofstream f(out_dir + "/reproduce_fssmc.json");
  if (!f) throw std::runtime_error("cannot write " + out_dir + "/reproduce_fssmc.json");
  f << out.dump(2) << "\n";
  log << "\nwrote " << out_dir << "/reproduce_fssmc.json and fig6..fig9 SVGs\n";
}

}  // namespace

json run_fssmc_experiment(const std::string& repo, const std::string& out_dir, std::ostream& log,
                          const FssmcExperimentOptions& options) {
  std::filesystem::create_directories(out_dir);
  const FssmcConfigs c{Config::load_file(repo + "/config/plants/ieej_v1.yaml"),
                       Config::load_file(repo + "/config/controllers/smc.yaml"),
                       Config::load_file(repo + "/config/controllers/fssmc.yaml"),
                       Config::load_file(repo + "/config/controllers/fssmc_adaptive.yaml"),
                       options};
  const Config& pf = c.fssmc.at("peak_filter");
  const PeakDesign d{pf.number("a"), pf.number("b"), pf.number("phase_deg", 0.0, Range{})};
  const SetComparison cmp = compare_sets(c, d, out_dir, log);
  const json paper_filter = paper_three_peak_filter(c, log);
  const json scan = design_scan(c, d, cmp.picked, log);
  plot_fig9(out_dir, cmp);
  const json adaptive = adaptive_comparison(c, cmp.picked, log);
  const json variations = variations_check(c, cmp.picked, log);
  const json out = {{"rows", cmp.rows},    {"paper", cmp.paper},   {"paper_filter", paper_filter},
                    {"design_scan", scan}, {"adaptive", adaptive}, {"variations", variations}};
  write_fssmc_json(out_dir, out, log);
  return out;
}

}  // namespace hddservo::experiments
