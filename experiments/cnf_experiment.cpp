#include "experiments/cnf_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "common/plot.hpp"
#include "controller/cnf.hpp"
#include "controller/ptos.hpp"
#include "plant/disturbance.hpp"
#include "plant/emulator.hpp"
#include "refgen/planners.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;

double sweep_band(double r) { return std::max(0.002 * std::abs(r), 0.01); }

LawSeekResult run_law_seek(const Config& plant_config, const Config& law_config, double seek_length,
                           const LawSeekOptions& o) {
  auto model = plant::make_plant_model(plant_config);
  const plant::PlantInfo info = model->info();
  auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  plant::PlantEmulator emulator(std::move(model),
                                plant::make_disturbances(o.disturbances, info, o.seed));
  auto* cnf = dynamic_cast<controller::CnfLaw*>(law.get());
  auto* ptos = dynamic_cast<controller::PtosLaw*>(law.get());
  if (o.full_state) {
    // The law is fed the plant's true (y, v) through its input (ControlInput::state), never a
    // handle on the plant.
    if (cnf != nullptr)
      cnf->use_full_state(true);
    else if (ptos != nullptr)
      ptos->use_full_state(true);
    else
      throw std::invalid_argument("run_law_seek: full_state needs a ptos or cnf law");
  }
  const refgen::StepPlanner planner;
  const double T = info.sample_time_s;
  const int64_t n = o.start_seq + static_cast<int64_t>(std::llround(o.window_s / T));
  const double target = o.initial_position + seek_length;
  LawSeekResult r;
  r.law = law->name();
  r.seek_length = seek_length;
  r.band = o.band;
  r.start_seq = o.start_seq;
  r.trace =
      run_lockstep(emulator, *law, planner, o.initial_position, {SeekSpec{o.start_seq, target}}, n,
                   {.full_state_measurement = o.full_state});
  r.metrics = monitor::seek_metrics(r.trace.measured, r.trace.u, o.start_seq, n, o.initial_position,
                                    target, o.band, T);
  if (cnf != nullptr) {
    // rho as the law computed it: eq. (39) on the position it fed back, from the state at the seek
    // command.
    r.beta = cnf->active_gains().beta;
    const double start = cnf->seek_start();
    const std::vector<double>& y = o.full_state ? r.trace.true_position : r.trace.measured;
    r.rho.assign(static_cast<size_t>(n), 0.0);
    for (int64_t k = o.start_seq; k < n; ++k)
      r.rho[static_cast<size_t>(k)] =
          controller::cnf_rho(r.beta, (target - y[static_cast<size_t>(k)]) / (target - start));
  }
  return r;
}

namespace {

using nlohmann::json;

std::string fmt(double v, int prec = 2) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}
std::string sci(double v, int prec = 4) {
  std::ostringstream s;
  s << std::scientific << std::setprecision(prec) << v;
  return s.str();
}
std::vector<double> to_vec(const Eigen::RowVectorXd& v) { return {v.data(), v.data() + v.size()}; }

json metrics_json(const LawSeekResult& r) {
  return {{"settling_ms", r.metrics.settling_time_s * 1e3},
          {"settled", r.metrics.settled},
          {"overshoot", r.metrics.overshoot},
          {"peak_u", r.metrics.peak_abs_u},
          {"band", r.band}};
}

// Figs. 4-5: normalised position y / r, input u and (CNF) rho against time since the seek command
// [ms].
void plot_responses(const std::string& path, const std::string& title,
                    const std::vector<const LawSeekResult*>& runs, bool with_rho) {
  PlotSpec py{"normalised position", "time [ms]", "y / r", false, false, {}};
  PlotSpec pu{"control input", "time [ms]", "u [V]", false, false, {}};
  PlotSpec pr{"rho(r, y), eq. (39)", "time [ms]", "rho", false, false, {}};
  for (const LawSeekResult* r : runs) {
    Series sy, su, sr;
    sy.label = su.label = sr.label = r->law + " " + fmt(r->seek_length, 0) + " um";
    const double T = r->trace.sample_time_s;
    for (size_t k = static_cast<size_t>(r->start_seq); k < r->trace.size(); ++k) {
      const double t = static_cast<double>(static_cast<int64_t>(k) - r->start_seq) * T * 1e3;
      if (t > 12.0) break;
      sy.x.push_back(t);
      sy.y.push_back(r->trace.measured[k] / r->seek_length);
      su.x.push_back(t);
      su.y.push_back(r->trace.u[k]);
      if (!r->rho.empty()) {
        sr.x.push_back(t);
        sr.y.push_back(r->rho[k]);
      }
    }
    py.series.push_back(sy);
    pu.series.push_back(su);
    if (with_rho) pr.series.push_back(sr);
  }
  std::vector<PlotSpec> panels{py, pu};
  if (with_rho) panels.push_back(pr);
  write_svg_panels(path, title, panels);
}

struct SweepRow {
  double seek;
  LawSeekResult ptos, cnf;
};

json sweep(const Config& plant, const Config& ptos, const Config& cnf,
           const std::vector<double>& lengths, double window_s, const std::string& unit,
           const std::string& plot_path, const std::string& title, std::ostream& log) {
  json rows = json::array();
  Series sp{"PTOS", {}, {}}, sc{"CNF (scheduled)", {}, {}};
  Series op{"PTOS", {}, {}}, oc{"CNF (scheduled)", {}, {}};
  log << "  seek [" << unit
      << "]  band  | PTOS settle [ms] overshoot | CNF settle [ms] overshoot | CNF gain [%]\n";
  for (double r : lengths) {
    LawSeekOptions o;
    o.band = sweep_band(r);
    o.window_s = window_s;
    const LawSeekResult a = run_law_seek(plant, ptos, r, o);
    const LawSeekResult b = run_law_seek(plant, cnf, r, o);
    const double ta = a.metrics.settling_time_s * 1e3, tb = b.metrics.settling_time_s * 1e3;
    const double gain = 100.0 * (ta - tb) / ta;
    log << "  " << std::setw(9) << fmt(r, 0) << "  " << std::setw(5) << fmt(o.band, 3) << " | "
        << std::setw(9) << fmt(ta, 3) << (a.metrics.settled ? " " : "*") << std::setw(10)
        << fmt(a.metrics.overshoot, 3) << " | " << std::setw(9) << fmt(tb, 3)
        << (b.metrics.settled ? " " : "*") << std::setw(10) << fmt(b.metrics.overshoot, 3) << " | "
        << std::setw(7) << fmt(gain, 1) << "\n";
    rows.push_back({{"seek", r},
                    {"band", o.band},
                    {"ptos", metrics_json(a)},
                    {"cnf", metrics_json(b)},
                    {"cnf_beta", b.beta},
                    {"improvement_pct", gain}});
    sp.x.push_back(r);
    sp.y.push_back(ta);
    sc.x.push_back(r);
    sc.y.push_back(tb);
    op.x.push_back(r);
    op.y.push_back(std::max(a.metrics.overshoot / r * 100.0, 1e-4));
    oc.x.push_back(r);
    oc.y.push_back(std::max(b.metrics.overshoot / r * 100.0, 1e-4));
  }
  log << "  (* : not settled within the " << fmt(window_s * 1e3, 0) << " ms window)\n";
  write_svg_panels(
      plot_path, title,
      {PlotSpec{
           "settling time", "seek length [" + unit + "]", "settling [ms]", true, false, {sp, sc}},
       PlotSpec{"overshoot (floored at 1e-4 %)",
                "seek length [" + unit + "]",
                "overshoot [% of seek]",
                true,
                true,
                {op, oc}}});
  return rows;
}

// The configs the experiment runs: the CNF paper's plant (4) and the laws' YAML under config/.
struct CnfConfigs {
  Config plant;      // config/plants/cnf_st31276a.yaml, eq. (4) [V -> um], 10 kHz
  Config ptos;       // config/controllers/ptos.yaml, eqs. (45)-(46), the paper's parameters
  Config cnf;        // config/controllers/cnf.yaml, eqs. (41)-(44), the printed gains
  Config cnf_sched;  // config/controllers/cnf_scheduled.yaml, gains from the Sec. IV procedure
};

CnfConfigs load_cnf_configs(const std::filesystem::path& cfg) {
  return {Config::load_file((cfg / "plants/cnf_st31276a.yaml").string()),
          Config::load_file((cfg / "controllers/ptos.yaml").string()),
          Config::load_file((cfg / "controllers/cnf.yaml").string()),
          Config::load_file((cfg / "controllers/cnf_scheduled.yaml").string())};
}

// One row of the paper's Table I: seek length and settle band [um], settling times [ms],
// improvement [%].
struct PaperRow {
  double seek, band, ptos_ms, cnf_ms, improvement;
};

// Table I's results: its JSON rows and variants, and the four runs behind Figs. 4-5.
struct TableOne {
  std::vector<LawSeekResult> runs;  // PTOS 100, CNF 100, PTOS 300, CNF 300
  json rows = json::array();
  json variants = json::array();
};

// Table I, one seek length: PTOS and CNF (estimator (47)) settling time [ms] beside the paper's,
// the improvement [%], overshoot [um] and peak |u| [V]; appended to `table`.
void table_one_row(const CnfConfigs& c, const PaperRow& p, const LawSeekOptions& o, TableOne& table,
                   std::ostream& log) {
  const LawSeekResult a = run_law_seek(c.plant, c.ptos, p.seek, o);
  const LawSeekResult b = run_law_seek(c.plant, c.cnf, p.seek, o);
  const double ta = a.metrics.settling_time_s * 1e3, tb = b.metrics.settling_time_s * 1e3;
  log << "  " << std::setw(9) << fmt(p.seek, 0) << std::setw(10) << fmt(p.band, 1) << " | "
      << std::setw(8) << fmt(ta) << " / " << fmt(p.ptos_ms, 1) << "       | " << std::setw(7)
      << fmt(tb) << " / " << fmt(p.cnf_ms, 1) << "       | " << std::setw(8)
      << fmt(100.0 * (ta - tb) / ta, 1) << " / " << fmt(p.improvement, 0) << "                  | "
      << fmt(a.metrics.overshoot, 3) << " / " << fmt(b.metrics.overshoot, 3) << "             | "
      << fmt(a.metrics.peak_abs_u) << " / " << fmt(b.metrics.peak_abs_u) << "\n";
  for (const LawSeekResult* r : {&a, &b})
    table.rows.push_back({{"law", r == &a ? "PTOS" : "CNF"},
                          {"seek_um", static_cast<int>(p.seek)},
                          {"settling_ms", r->metrics.settling_time_s * 1e3},
                          {"overshoot_um", r->metrics.overshoot},
                          {"peak_u_v", r->metrics.peak_abs_u}});
  table.runs.push_back(a);
  table.runs.push_back(b);
}

// Table I's variants at one seek length: PTOS and CNF fed back the plant's true (y, v) (no
// estimator), and CNF with gains from our Sec. IV design procedure (cnf_scheduled.yaml); settling
// [ms], overshoot [um].
void table_one_variants(const CnfConfigs& c, const PaperRow& p, const LawSeekOptions& o,
                        TableOne& table, std::ostream& log) {
  LawSeekOptions of = o;
  of.full_state = true;
  const LawSeekResult af = run_law_seek(c.plant, c.ptos, p.seek, of);
  const LawSeekResult bf = run_law_seek(c.plant, c.cnf, p.seek, of);
  const LawSeekResult bs = run_law_seek(c.plant, c.cnf_sched, p.seek, o);
  log << "      full state: PTOS " << fmt(af.metrics.settling_time_s * 1e3) << " ms, CNF "
      << fmt(bf.metrics.settling_time_s * 1e3)
      << " ms;  CNF with designed (scheduled) gains: " << fmt(bs.metrics.settling_time_s * 1e3)
      << " ms, overshoot " << fmt(bs.metrics.overshoot, 3) << " um\n";
  table.variants.push_back({{"seek_um", p.seek},
                            {"ptos_full_state", metrics_json(af)},
                            {"cnf_full_state", metrics_json(bf)},
                            {"cnf_scheduled", metrics_json(bs)}});
}

// Table I (simulation): seeks of 100 and 300 um on model (4) at 10 kHz with the velocity estimator
// (47), settle bands 0.2 and 0.5 um (Sec. V), ours beside the paper's, and the variants of each
// row.
TableOne table_one(const CnfConfigs& c, std::ostream& log) {
  const PaperRow paper[2] = {{100.0, 0.2, 5.6, 3.7, 34.0}, {300.0, 0.5, 5.9, 4.3, 27.0}};
  TableOne table;
  log << "Table I (simulation): 4th-order model (4), 10 kHz, velocity estimator (47), step of r at "
         "t = 0\n";
  log << "  seek [um] band [um] | PTOS ours / paper [ms] | CNF ours / paper [ms] | improvement "
         "ours / "
         "paper [%] |"
         " overshoot PTOS / CNF [um] | peak |u| PTOS / CNF [V]\n";
  for (const PaperRow& p : paper) {
    LawSeekOptions o;
    o.band = p.band;
    table_one_row(c, p, o, table, log);
    table_one_variants(c, p, o, table, log);
  }
  return table;
}

// The paper's Table I as printed: settling times [ms] and improvement [%].
json paper_table_one_json() {
  return json::array(
      {{{"seek_um", 100}, {"ptos_ms", 5.6}, {"cnf_ms", 3.7}, {"improvement_pct", 34}},
       {{"seek_um", 300}, {"ptos_ms", 5.9}, {"cnf_ms", 4.3}, {"improvement_pct", 27}}});
}

// One line of the gains check: F, wn [Hz], zeta, W, N = B'P(A + BF) of (43)-(44), beta, beta N,
// rho*.
void print_gains(std::ostream& log, int seek_um, const char* what, const controller::CnfGains& g) {
  log << "  " << seek_um << " um " << what << ": F = [" << sci(g.F(0)) << ", " << sci(g.F(1))
      << "], wn = " << fmt(g.natural_freq_rad_s / (2.0 * M_PI), 1)
      << " Hz, zeta = " << fmt(g.damping, 3) << ", W = diag(" << sci(g.W(0, 0), 3) << ", "
      << sci(g.W(1, 1), 3) << "), N = B'P(A+BF) = [" << sci(g.N(0)) << ", " << sci(g.N(1))
      << "], beta = " << sci(g.beta, 3) << ", beta N = [" << sci(g.beta * g.N(0)) << ", "
      << sci(g.beta * g.N(1)) << "], rho* = " << sci(g.rho_star, 3) << "\n";
}

// CNF gains as JSON: F, N, beta, W, P, G, H of eq. (12), rho*, wn [Hz] and damping.
json gains_json(const controller::CnfGains& g) {
  return json{{"F", to_vec(g.F)},
              {"N", to_vec(g.N)},
              {"beta", g.beta},
              {"W_diag", {g.W(0, 0), g.W(1, 1)}},
              {"P", {{g.P(0, 0), g.P(0, 1)}, {g.P(1, 0), g.P(1, 1)}}},
              {"G", g.G},
              {"H_eq12", g.H},
              {"rho_star", g.rho_star},
              {"wn_hz", g.natural_freq_rad_s / (2.0 * M_PI)},
              {"damping", g.damping}};
}

// The gains printed in the paper, eqs. (43)-(44), against our Sec. IV design procedure (defaults of
// CnfDesignSpec) on the rigid body of model (4) (a = 6.4013e7 um/(s^2 V), T = 1e-4 s, |u| <= 3 V),
// at 100 and 300 um.
json gains_check(std::ostream& log) {
  const controller::CnfDesignModel m = controller::rigid_body_design_model(6.4013e7, 1e-4, 3.0);
  const controller::CnfDesignSpec spec;
  json gains = json::array();
  log << "\nCNF gains: printed (43)-(44) against the Sec. IV design procedure (defaults of "
         "CnfDesignSpec)\n";
  for (int r : {100, 300}) {
    const controller::CnfGains p = controller::paper_cnf_gains(m, r);
    const controller::CnfGains d = controller::design_cnf(m, r, spec);
    print_gains(log, r, "printed ", p);
    print_gains(log, r, "designed", d);
    gains.push_back({{"seek_um", r}, {"printed", gains_json(p)}, {"designed", gains_json(d)}});
  }
  return gains;
}

// Figs. 4-5 from Table I's runs: CNF (with rho) and PTOS, 100 and 300 um, SVG in `out_dir`.
void plot_figs_4_5(const std::filesystem::path& out_dir, const TableOne& table, std::ostream& log) {
  plot_responses((out_dir / "cnf_fig4_cnf.svg").string(), "CNF, simulation (cf. Fig. 4)",
                 {&table.runs[1], &table.runs[3]}, true);
  plot_responses((out_dir / "cnf_fig5_ptos.svg").string(), "PTOS, simulation (cf. Fig. 5)",
                 {&table.runs[0], &table.runs[2]}, false);
  log << "\nplots: " << (out_dir / "cnf_fig4_cnf.svg").string() << ", "
      << (out_dir / "cnf_fig5_ptos.svg").string() << "\n";
}

// The seek lengths of the sweeps [um on cnf_st31276a, track on ieej_v1].
const std::vector<double> kSweepLengths{1, 2, 5, 10, 20, 50, 100, 200, 300, 500, 1000};

// Beyond the paper: PTOS (the paper's parameters) against scheduled CNF on model (4) over 1 .. 1000
// um, band sweep_band(), 50 ms windows; plot cnf_sweep.svg.
json cnf_plant_sweep(const CnfConfigs& c, const std::filesystem::path& out_dir, std::ostream& log) {
  log << "\nSeek-length sweep on cnf_st31276a: PTOS (paper's parameters) against CNF scheduled "
         "over "
         "1..1000 um"
         " (settle band 0.2 % of the seek, at least 0.01 um)\n";
  return {{"plant", "cnf_st31276a"},
          {"band_rule", "max(0.002 * seek, 0.01)"},
          {"rows", sweep(c.plant, c.ptos, c.cnf_sched, kSweepLengths, 0.05, "um",
                         (out_dir / "cnf_sweep.svg").string(),
                         "PTOS vs scheduled CNF on cnf_st31276a", log)}};
}

// Beyond the paper: the same sweep on ieej_v1 in seek mode (mode 1 -> 1/s^2, tracks, A, |u| <= 1 A,
// 26.4 kHz, Tu = Ts / 2) up to 10000 tracks, 20 ms windows; plot cnf_sweep_ieej.svg. Skipped (and
// said so in the JSON) when the plant file cannot be loaded.
json ieej_sweep(const std::filesystem::path& cfg, const std::filesystem::path& out_dir,
                std::ostream& log) {
  const std::filesystem::path ieej_path = cfg / "plants/ieej_v1.yaml";
  try {
    const Config ieej_base = Config::load_file(ieej_path.string());
    // Seek mode (mode 1 -> 1/s^2); amplifier limit 1 A (our choice: the benchmark gives none).
    YAML::Node n = YAML::Clone(ieej_base.node());
    n["seek_mode"] = true;
    n["input_limit"] = 1.0;
    const Config ieej(n, ieej_path.string() + " (seek_mode: true, input_limit: 1.0)",
                      ieej_base.path());
    // PTOS by Workman's design and CNF by the Sec. IV procedure, in the paper's ratios: PTOS linear
    // bandwidth 1.13 x the CNF wn cap (170 Hz / 150 Hz there, 340 Hz / 300 Hz here), and the
    // estimator's bandwidth -ln(p) / T about 5.4 x the cap (p = 0.6 at 10 kHz there, p = 0.7 at
    // 26.4 kHz here). A 450 Hz cap with p = 0.6 limit-cycles at +-0.05 track: nothing here notches
    // the 4.1 kHz butterfly mode.
    const Config ptos_ieej = Config::parse(
        "law: ptos\nu_max: 1.0\ndesign: { bandwidth_hz: 340, discount_factor: 0.62 }\nestimator: { "
        "pole: 0.7 }\n",
        "cnf_experiment: ptos for ieej_v1");
    const Config cnf_ieej = Config::parse(
        "law: cnf\nu_max: 1.0\ndesign: { damping: 0.3, max_natural_freq_hz: 300, input_fraction: "
        "0.97, "
        "velocity_weight: 2.0e-5, slow_pole_ratio: 1.25, seek_lengths: { from: 1, to: 10000, "
        "count: 41 "
        "} }\n"
        "estimator: { pole: 0.7 }\n",
        "cnf_experiment: cnf for ieej_v1");
    // Up to 10000 tracks: with 1 A the linear parts saturate only beyond about 1000 tracks.
    std::vector<double> ieej_lengths = kSweepLengths;
    ieej_lengths.insert(ieej_lengths.end(), {3000.0, 10000.0});
    log << "\nThe same on ieej_v1 in seek mode (tracks, A; |u| <= 1 A, our choice), 26.4 kHz, Tu = "
           "Ts / "
           "2\n";
    return {{"plant", "ieej_v1 (seek_mode)"},
            {"input_limit_a", 1.0},
            {"band_rule", "max(0.002 * seek, 0.01)"},
            {"rows", sweep(ieej, ptos_ieej, cnf_ieej, ieej_lengths, 0.02, "track",
                           (out_dir / "cnf_sweep_ieej.svg").string(),
                           "PTOS vs scheduled CNF on ieej_v1 (seek mode)", log)}};
  } catch (const std::exception& e) {
    log << "\nieej_v1 comparison skipped: " << e.what() << "\n";
    return {{"skipped", e.what()}};
  }
}

// Writes DIR/reproduce_cnf.json (2-space indented) and says so in the log.
void write_cnf_json(const std::filesystem::path& out_dir, const json& out, std::ostream& log) {
  const std::filesystem::path json_path = out_dir / "reproduce_cnf.json";
  std::ofstream f(json_path);
  if (!f) throw std::runtime_error("cannot write " + json_path.string());
  f << out.dump(2) << "\n";
  log << "\nwrote " << json_path.string() << "\n";
}

}  // namespace

nlohmann::json run_cnf_experiment(const std::string& repo_dir, const std::string& out_dir,
                                  std::ostream& log) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  const fs::path cfg = fs::path(repo_dir) / "config";
  const CnfConfigs configs = load_cnf_configs(cfg);
  json out;
  const TableOne table = table_one(configs, log);
  out["rows"] = table.rows;
  out["paper_table_I"] = paper_table_one_json();
  out["variants"] = table.variants;
  out["gains"] = gains_check(log);
  plot_figs_4_5(out_dir, table, log);
  out["sweep"] = cnf_plant_sweep(configs, out_dir, log);
  out["ieej_sweep"] = ieej_sweep(cfg, out_dir, log);
  write_cnf_json(out_dir, out, log);
  return out;
}

}  // namespace hddservo::experiments
