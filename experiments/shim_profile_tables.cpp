// Sections 1-4 of `servo reproduce shim`, on the Shim & Morris planner alone: the seek table, the
// seek time curve (Fig. 4), Section IV's transition table against the exact search, and the
// reference plots (Figs. 4, 5, 6, 8, 9).
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "common/plot.hpp"
#include "experiments/shim_experiment.hpp"
#include "experiments/shim_steps.hpp"
#include "refgen/shim_morris.hpp"

namespace hddservo::experiments {

double max_didt(const std::vector<double>& current_a, double sample_time_s) {
  double m = 0.0;
  for (size_t k = 1; k < current_a.size(); ++k)
    m = std::max(m, std::abs(current_a[k] - current_a[k - 1]) / sample_time_s);
  return m;
}

namespace {

using refgen::SeekSolution;
using refgen::ShimMorrisPlanner;
using refgen::Vec3;

std::vector<double> levels(int n) {
  std::vector<double> w;
  for (int i = 1; i <= n; ++i)
    w.push_back(static_cast<double>(i) / (n + 1));  // a + i/(n+1) (b - a)
  return w;
}

struct Profile {
  std::vector<double> t, u, pos, vel, cur;
  Vec3 final_state = Vec3::Zero();
};

Profile profile_of(const ShimMorrisPlanner& p, const SeekSolution& s,
                   const std::vector<double>& w) {
  std::vector<Vec3> x;
  std::vector<double> u;
  p.simulate(s, w, x, u);
  Profile r;
  const double Ts = p.model().sample_time_s;
  for (size_t k = 0; k < x.size(); ++k) {
    r.t.push_back(static_cast<double>(k) * Ts * 1e3);
    r.u.push_back(u[k]);
    r.pos.push_back(x[k](0));
    r.vel.push_back(x[k](1));
    r.cur.push_back(x[k](2));
  }
  r.final_state = x.back();
  return r;
}

nlohmann::json timing_json(const SeekSolution& s) {
  return {{"stages", s.timing.stages},
          {"k_cv", s.timing.k_cv},
          {"k_sw", s.timing.k_sw},
          {"k_settle", s.timing.k_settle},
          {"kf", s.timing.k_f}};
}

void profile_plot(const std::string& path, const std::string& title,
                  const std::vector<std::pair<std::string, Profile>>& ps) {
  PlotSpec u{"control voltage u_r", "time [ms]", "V", false, false, {}};
  PlotSpec pos{"position reference", "time [ms]", "track", false, false, {}};
  PlotSpec vel{"velocity reference", "time [ms]", "track/sample", false, false, {}};
  PlotSpec cur{"current reference (feed-forward current)", "time [ms]", "A", false, false, {}};
  for (const auto& [label, p] : ps) {
    u.series.push_back({label, p.t, p.u});
    pos.series.push_back({label, p.t, p.pos});
    vel.series.push_back({label, p.t, p.vel});
    cur.series.push_back({label, p.t, p.cur});
  }
  write_svg_panels(path, title, {u, pos, vel, cur});
}

// The seek table's columns by number of intermediate levels n = 0, 1, 2 (levels(n)): with the
// timing re-chosen for the levels, max |di/dt| [A/s], k_f, the timing and voltages [V], the
// final-state errors [track, track/s, A]; with the 0-level timing fixed (voltages re-solved by
// (11)), max |di/dt| [A/s] and whether the voltages stay within the supply (null when the stages
// are too short for the levels).
struct LevelColumns {
  nlohmann::json didt, didt_fixed, kf_levels, timings = nlohmann::json::object(),
                                              errs = nlohmann::json::object();
};

LevelColumns level_columns(const ShimMorrisPlanner& P, double D, const SeekSolution& s0,
                           std::vector<std::pair<std::string, Profile>>& profiles) {
  const double Ts = P.model().sample_time_s;
  LevelColumns c;
  for (int n = 0; n <= 2; ++n) {
    const auto w = levels(n);
    const SeekSolution sr = n == 0 ? s0 : P.search(D, w);
    const Profile pr = profile_of(P, sr, w);
    c.didt[std::to_string(n)] = max_didt(pr.cur, Ts);
    c.kf_levels[std::to_string(n)] = sr.timing.k_f;
    c.timings[std::to_string(n)] = timing_json(sr);
    c.timings[std::to_string(n)]["umax_v"] = sr.u_max;
    c.timings[std::to_string(n)]["umin_v"] = sr.u_min;
    c.errs[std::to_string(n)] = {pr.final_state(0) - D, pr.final_state(1) / Ts, pr.final_state(2)};
    profiles.push_back({std::to_string(n) + " levels", pr});
    // Fixed timing: the 0-level samples, voltages re-solved by (11) with the levels.
    const SeekSolution sf = P.solve(D, s0.timing, w);
    if (sf.valid) {
      const Profile pf = profile_of(P, sf, w);
      const bool within = std::abs(sf.u_max) <= P.params().voltage_limit_v &&
                          std::abs(sf.u_min) <= P.params().voltage_limit_v;
      c.didt_fixed[std::to_string(n)] = max_didt(pf.cur, Ts);
      c.didt_fixed[std::to_string(n) + "_within_supply"] = within;
    } else {
      c.didt_fixed[std::to_string(n)] = nullptr;  // stages too short for the levels at this timing
    }
  }
  return c;
}

// One row of the seek table as JSON: the time-optimal solution without levels (stages, k_cv, k_sw,
// k_settle, k_f [samples], u_cv, u_max, u_min [V], seek time [s]), its final-state errors and the
// level columns.
nlohmann::json seek_row_json(double D, const SeekSolution& s0, const Profile& p0, double Ts,
                             const LevelColumns& c) {
  nlohmann::json row;
  row["seek_tracks"] = D;
  row["stages"] = s0.timing.stages;
  row["kf"] = s0.timing.k_f;
  row["k_sw"] = s0.timing.k_sw;
  row["k_settle"] = s0.timing.k_settle;
  row["k_cv"] = s0.timing.k_cv;
  row["ucv_v"] = s0.u_cv;
  row["seek_time_s"] = s0.timing.k_f * Ts;
  row["umax_v"] = s0.u_max;
  row["umin_v"] = s0.u_min;
  row["final_pos_err_track"] = p0.final_state(0) - D;
  row["final_vel_err"] = p0.final_state(1) / Ts;
  row["final_cur_err_a"] = p0.final_state(2);
  row["didt_max_a_per_s"] = c.didt;
  row["didt_max_fixed_timing_a_per_s"] = c.didt_fixed;
  row["kf_by_levels"] = c.kf_levels;
  row["timing_by_levels"] = c.timings;
  row["final_err_by_levels"] = c.errs;
  return row;
}

void print_seek_table_header(const ShimMorrisPlanner& P, const std::string& plant_name,
                             std::ostream& log) {
  const double Ts = P.model().sample_time_s;
  log << "Shim & Morris seeks on " << plant_name << " (Ts = " << Ts * 1e6
      << " us, |u| <= " << P.params().voltage_limit_v
      << " V, |v| <= " << P.params().velocity_limit_track_per_s << " track/s)\n";
  log << "The paper gives no numeric table (Figs. 2-9 only, no axis values in the text): ours "
         "below.\n";
  log << std::setw(7) << "tracks" << std::setw(4) << "st" << std::setw(5) << "kcv" << std::setw(5)
      << "ksw" << std::setw(6) << "kset" << std::setw(5) << "kf" << std::setw(9) << "umax V"
      << std::setw(9) << "umin V" << std::setw(11) << "pos err" << std::setw(11) << "vel err/s"
      << std::setw(11) << "cur err A"
      << "   |di/dt|max A/s: 0 / 1 / 2 levels (re-chosen)"
      << "   [fixed timing]\n";
}

// A JSON number in 3 significant digits, "n/a" for null.
std::string number_text(const nlohmann::json& j) {
  std::ostringstream os;
  if (j.is_null())
    os << "n/a";
  else
    os << std::setprecision(3) << j.get<double>();
  return os.str();
}

void print_seek_row(double D, const SeekSolution& s0, const Profile& p0, double Ts,
                    const LevelColumns& c, std::ostream& log) {
  log << std::setw(7) << D << std::setw(4) << s0.timing.stages << std::setw(5) << s0.timing.k_cv
      << std::setw(5) << s0.timing.k_sw << std::setw(6) << s0.timing.k_settle << std::setw(5)
      << s0.timing.k_f << std::setw(9) << std::setprecision(4) << s0.u_max << std::setw(9)
      << s0.u_min << std::setw(11) << std::setprecision(2) << p0.final_state(0) - D << std::setw(11)
      << p0.final_state(1) / Ts << std::setw(11) << p0.final_state(2) << "   "
      << number_text(c.didt["0"]) << " / " << number_text(c.didt["1"]) << " / "
      << number_text(c.didt["2"]) << " (kf " << c.kf_levels["0"] << "/" << c.kf_levels["1"] << "/"
      << c.kf_levels["2"] << ")   [" << number_text(c.didt_fixed["0"]) << " / "
      << number_text(c.didt_fixed["1"]) << " / " << number_text(c.didt_fixed["2"]) << "]\n";
}

// The profiles of each seek length by number of intermediate levels (labels "0 levels", ...).
using LevelProfiles = std::map<double, std::vector<std::pair<std::string, Profile>>>;

// Section 1: the five seek lengths 1, 10, 100, 1000, 10000 tracks (the paper gives no numeric
// table: ours), printed and as JSON rows; fills `profiles` for the figures.
nlohmann::json seek_table(const ShimMorrisPlanner& P, const std::string& plant_name,
                          LevelProfiles& profiles, std::ostream& log) {
  const double Ts = P.model().sample_time_s;
  print_seek_table_header(P, plant_name, log);
  nlohmann::json rows = nlohmann::json::array();
  const std::vector<double> lengths = {1, 10, 100, 1000, 10000};
  for (double D : lengths) {
    const SeekSolution s0 = P.search(D, {});
    const Profile p0 = profile_of(P, s0, {});
    const LevelColumns c = level_columns(P, D, s0, profiles[D]);
    rows.push_back(seek_row_json(D, s0, p0, Ts, c));
    print_seek_row(D, s0, p0, Ts, c, log);
  }
  return rows;
}

// Section 2, Fig. 4 computed: seek time k_f Ts [s] (the smallest feasible k_f) against seek length
// over 41 log-spaced lengths 1 .. max_len [track]; DIR/fig4_seek_time.svg.
nlohmann::json seek_time_curve(const ShimMorrisPlanner& P, double max_len,
                               const std::string& out_dir) {
  const double Ts = P.model().sample_time_s;
  nlohmann::json curve = nlohmann::json::array();
  std::vector<double> cx, cy, grid;
  for (int i = 0; i <= 40; ++i) {
    const double D = std::round(std::pow(10.0, std::log10(max_len) * i / 40.0));
    if (!grid.empty() && D == grid.back()) continue;
    grid.push_back(D);
    const SeekSolution s = P.search(D, {});
    curve.push_back({{"seek_tracks", D},
                     {"kf", s.timing.k_f},
                     {"stages", s.timing.stages},
                     {"seek_time_s", s.timing.k_f * Ts}});
    cx.push_back(D);
    cy.push_back(s.timing.k_f * Ts * 1e3);
  }
  write_svg_plot(out_dir + "/fig4_seek_time.svg",
                 {"Fig. 4: seek time vs seek length (computed: smallest feasible k_f)",
                  "seek length [track]",
                  "seek time [ms]",
                  true,
                  false,
                  {{"k_f Ts", cx, cy}}});
  return curve;
}

// Section 3, the paper's Section IV: the processor-friendly timing from a transition table (24
// log-spaced grid lengths) against the exact search over 60 log-spaced lengths: the k_f error of
// the raw lookup and after the local nudge [samples], and the solves each needs.
nlohmann::json transition_table_check(const ShimMorrisPlanner& P, double max_len,
                                      std::ostream& log) {
  ShimMorrisPlanner fast(P.model(), P.params());
  std::vector<double> tgrid;
  for (int i = 0; i < 24; ++i)
    tgrid.push_back(std::round(std::pow(10.0, std::log10(max_len) * i / 23.0)));
  fast.build_transition_table(tgrid);
  int worst_extra = 0, count = 0, raw_worst = 0;
  double sum_extra = 0.0;
  refgen::SearchStats st_fast, st_exact;
  nlohmann::json pts = nlohmann::json::array();
  for (int i = 0; i < 60; ++i) {
    const double D = std::round(std::pow(10.0, 0.05 + (std::log10(max_len) - 0.1) * i / 59.0));
    const SeekSolution e = P.search(D, {}, &st_exact);
    const SeekSolution f = fast.fast_timing(D, {}, &st_fast);
    const refgen::SeekTiming raw = fast.transition_table()->lookup(D);
    const int extra = f.timing.k_f - e.timing.k_f;
    worst_extra = std::max(worst_extra, std::abs(extra));
    raw_worst = std::max(raw_worst, std::abs(raw.k_f - e.timing.k_f));
    sum_extra += extra;
    ++count;
    pts.push_back({{"seek_tracks", D},
                   {"kf_exact", e.timing.k_f},
                   {"kf_table_raw", raw.k_f},
                   {"kf_fast", f.timing.k_f}});
  }
  log << "\nSection IV transition table (" << tgrid.size() << " grid lengths) vs exact search over "
      << count << " lengths: raw lookup |dkf| <= " << raw_worst
      << ", after local nudge |dkf| <= " << worst_extra << " (mean " << sum_extra / count
      << "); solves " << st_fast.solves << " vs " << st_exact.solves << "\n";
  return {{"grid_points", tgrid.size()},
          {"test_lengths", count},
          {"max_abs_kf_error_raw_lookup", raw_worst},
          {"max_abs_kf_error_after_nudge", worst_extra},
          {"mean_kf_error_after_nudge", sum_extra / count},
          {"solves_fast", st_fast.solves},
          {"solves_exact", st_exact.solves},
          {"points", pts}};
}

// Section 4: the reference plots of Figs. 5 (four-stage, 1000 tracks), 6 (five-stage, 10000
// tracks), 8 (one intermediate level) and 9 (di/dt [A/s] with 0, 1, 2 levels, 10000 tracks).
void plot_profile_figures(const LevelProfiles& profiles, double Ts, const std::string& out_dir) {
  const auto& p1000 = profiles.at(1000);
  const auto& p10000 = profiles.at(10000);
  profile_plot(out_dir + "/fig5_four_stage.svg", "Fig. 5: four-stage seek, 1000 tracks",
               {p1000[0]});
  profile_plot(out_dir + "/fig6_five_stage.svg", "Fig. 6: five-stage seek, 10000 tracks",
               {p10000[0]});
  profile_plot(out_dir + "/fig8_intermediate.svg",
               "Fig. 8: five-stage seek with one intermediate level (10000 tracks)",
               {p10000[0], p10000[1]});
  PlotSpec d{"Fig. 9: rate of change of current, 10000 tracks",
             "time [ms]",
             "di/dt [A/s]",
             false,
             false,
             {}};
  for (const auto& [label, p] : p10000) {
    std::vector<double> t, v;
    for (size_t k = 1; k < p.cur.size(); ++k) {
      t.push_back(p.t[k]);
      v.push_back((p.cur[k] - p.cur[k - 1]) / Ts);
    }
    d.series.push_back({label, t, v});
  }
  write_svg_plot(out_dir + "/fig9_didt.svg", d);
}

}  // namespace

nlohmann::json shim_steps::profile_tables(const ShimMorrisPlanner& P, const std::string& plant_name,
                                          double max_len, const std::string& out_dir,
                                          std::ostream& log) {
  LevelProfiles profiles;
  nlohmann::json out;
  out["rows"] = seek_table(P, plant_name, profiles, log);
  out["seek_time_curve"] = seek_time_curve(P, max_len, out_dir);
  out["fast_timing"] = transition_table_check(P, max_len, log);
  plot_profile_figures(profiles, P.model().sample_time_s, out_dir);
  return out;
}

}  // namespace hddservo::experiments
