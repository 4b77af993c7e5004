#include "experiments/law_tuning.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>

#include "common/config.hpp"
#include "common/rng.hpp"
#include "controller/loop_model.hpp"
#include "experiments/ieej_batch.hpp"
#include "plant/ieej_model.hpp"
#include "scenario/loop.hpp"

namespace hddservo::experiments {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (char ch : s) {
    if (ch == sep) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  parts.push_back(cur);
  return parts;
}

double parse_number(const std::string& text, const std::string& what) {
  size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw std::invalid_argument(what + ": expected a finite number, got '" + text + "'");
  return v;
}

// The node at a dotted key (maps by key, lists by index), read-only; throws naming the key's first
// part that does not exist.
YAML::Node find_key(const YAML::Node& root, const std::string& key, const std::string& file) {
  std::string path;
  YAML::Node cur = root;
  for (const std::string& part : split(key, '.')) {
    const std::string here = path.empty() ? part : path + "." + part;
    if (part.empty())
      throw std::invalid_argument(file + ": --param " + key + ": empty part in the dotted key");
    if (cur.IsMap()) {
      const YAML::Node next = static_cast<const YAML::Node&>(cur)[part];
      if (!next)
        throw std::invalid_argument(file + ": --param " + key + ": no key '" + here +
                                    "' in the law file");
      cur.reset(next);
    } else if (cur.IsSequence()) {
      size_t used = 0;
      long index = -1;
      try {
        index = std::stol(part, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != part.size() || index < 0 || static_cast<size_t>(index) >= cur.size())
        throw std::invalid_argument(
            file + ": --param " + key + ": '" + here + "': expected an index 0.." +
            std::to_string(static_cast<long>(cur.size()) - 1) + " of the list '" + path + "'");
      cur.reset(static_cast<const YAML::Node&>(cur)[static_cast<size_t>(index)]);
    } else {
      throw std::invalid_argument(file + ": --param " + key + ": '" + path +
                                  "' is a number, not a map or list");
    }
    path = here;
  }
  if (!cur.IsScalar())
    throw std::invalid_argument(file + ": --param " + key +
                                ": expected a number, the key holds a map or a list");
  return cur;
}

void set_key(YAML::Node root, const std::string& key, double value) {
  YAML::Node cur = root;
  for (const std::string& part : split(key, '.')) {
    if (cur.IsSequence())
      cur.reset(cur[static_cast<size_t>(std::stol(part))]);
    else
      cur.reset(cur[part]);
  }
  cur = fmt::format("{}", value);  // shortest text that reads back to the same double
}

CaseMargins margins_of(const scenario::ScenarioSpec& spec) {
  const scenario::ScenarioLoop loop = scenario::analyze_scenario_loop(spec);
  CaseMargins m;
  if (!loop.linear) return m;
  const controller::LoopMargins& g = loop.analysis.margins;
  m.stable = g.stable;
  m.crossover_hz = g.crossover_hz;
  m.phase_margin_deg = g.phase_margin_deg;
  m.gain_margin_db = g.gain_margin_db;
  m.peak_sensitivity_db = g.peak_sensitivity_db;
  return m;
}

// g <= 0 is "no worse than the reference" (header); 10 where the candidate lacks a margin the
// reference has.
double no_worse(double reference, double candidate, bool larger_is_better, double scale) {
  if (!std::isfinite(reference)) return -1.0;
  if (!std::isfinite(candidate)) return 10.0;
  return (larger_is_better ? reference - candidate : candidate - reference) / scale;
}

nlohmann::json margins_json(const CaseMargins& m) {
  auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  return {{"stable", m.stable},
          {"crossover_hz", num(m.crossover_hz)},
          {"phase_margin_deg", num(m.phase_margin_deg)},
          {"gain_margin_db", num(m.gain_margin_db)},
          {"peak_sensitivity_db", num(m.peak_sensitivity_db)}};
}

}  // namespace

TuneParamRequest parse_tune_param(const std::string& arg) {
  TuneParamRequest r;
  const size_t eq = arg.find('=');
  r.key = arg.substr(0, eq);
  if (r.key.empty())
    throw std::invalid_argument("--param '" + arg + "': expected KEY or KEY=LO:HI");
  if (eq == std::string::npos) return r;
  const std::vector<std::string> b = split(arg.substr(eq + 1), ':');
  if (b.size() != 2) throw std::invalid_argument("--param " + arg + ": expected KEY=LO:HI");
  r.lo = parse_number(b[0], "--param " + r.key + " lower bound");
  r.hi = parse_number(b[1], "--param " + r.key + " upper bound");
  if (!(*r.lo < *r.hi))
    throw std::invalid_argument(
        "--param " + r.key + ": bounds out of order: expected LO < HI, got " + arg.substr(eq + 1));
  return r;
}

TuneObjective parse_tune_objective(const std::string& text) {
  TuneObjective o;
  o.text = text;
  if (text == "worst_nrpe") {
    o.kind = TuneObjective::Kind::worst_nrpe, o.w_nrpe = 1.0, o.w_rpepp = 0.0;
  } else if (text == "worst_rpepp") {
    o.kind = TuneObjective::Kind::worst_rpepp, o.w_nrpe = 0.0, o.w_rpepp = 1.0;
  } else if (text.rfind("weighted:", 0) == 0) {
    const std::vector<std::string> w = split(text.substr(9), ',');
    if (w.size() != 2)
      throw std::invalid_argument("--objective " + text + ": expected weighted:W_NRPE,W_RPEPP");
    o.kind = TuneObjective::Kind::weighted;
    o.w_nrpe = parse_number(w[0], "--objective weight of worst NRPE");
    o.w_rpepp = parse_number(w[1], "--objective weight of worst RPE p-p");
    if (o.w_nrpe < 0 || o.w_rpepp < 0 || o.w_nrpe + o.w_rpepp <= 0)
      throw std::invalid_argument("--objective " + text + ": expected weights >= 0, not both 0");
  } else {
    throw std::invalid_argument(
        "--objective: expected worst_nrpe, worst_rpepp or weighted:W1,W2, got '" + text + "'");
  }
  return o;
}

struct LawTuner::Impl {
  YAML::Node law;  // the law file's tree
  std::optional<scenario::ScenarioSpec>
      spec;  // the scenario with the law in place (no ScenarioSpec() exists)
  std::vector<scenario::ScenarioSpec> case_specs;  // per case, as `servo loop --case N` loads it
  DisturbanceRecord record;
  std::vector<CaseMargins> reference_margins;
};

LawTuner::LawTuner(const TuneOptions& o) : impl_(new Impl), options_(o) {
  try {
    const std::string& file = o.law_path;
    if (o.params.empty())
      throw std::invalid_argument("servo tune: expected at least one --param KEY[=LO:HI]");
    if (o.max_evals < 1 || o.starts < 1)
      throw std::invalid_argument("servo tune: expected --max-evals and --starts >= 1");
    if (o.method != "cobyla" && o.method != "bobyqa")
      throw std::invalid_argument("--method: expected cobyla or bobyqa, got '" + o.method + "'");
    const Config law_file = Config::load_file(file);
    impl_->law = YAML::Clone(law_file.node());
    for (const TuneParamRequest& p : o.params) {
      for (const TunedParam& q : params_)
        if (q.key == p.key)
          throw std::invalid_argument(file + ": --param " + p.key + ": given twice");
      const YAML::Node n = find_key(impl_->law, p.key, file);
      const double v = parse_number(n.Scalar(), file + ": " + p.key);
      TunedParam t{p.key, 0.0, 0.0, v, v};
      if (p.lo && p.hi) {
        if (!(*p.lo < *p.hi))
          throw std::invalid_argument(file + ": --param " + p.key +
                                      ": bounds out of order: expected LO < HI");
        t.lo = *p.lo, t.hi = *p.hi;
      } else if (v != 0.0) {
        t.lo = v - o.relative_default * std::abs(v), t.hi = v + o.relative_default * std::abs(v);
      } else {
        throw std::invalid_argument(
            file + ": --param " + p.key +
            ": the value is 0, so no relative default bounds: give KEY=LO:HI");
      }
      params_.push_back(t);
    }
    impl_->spec.emplace(scenario::load_scenario(o.scenario_path, o.overrides));
    impl_->spec->controller_config = law_file;
    const int version =
        plant::ieej_benchmark_version(plant::plant_model_kind(impl_->spec->plant_config));
    cases_ = o.cases;
    if (cases_.empty())
      for (int c = 1; c <= plant::ieej_variation_count(version); ++c) cases_.push_back(c);
    // The law must run on the fast simulator and, with margins constrained, have a linear model.
    try {
      const IeejBatch batch(*impl_->spec, cases_);
      impl_->record = batch.record();
    } catch (const std::exception& e) {
      throw std::invalid_argument(file + ": law: the fast simulator cannot run it on " +
                                  o.scenario_path + ": " + e.what());
    }
    for (int c : cases_) {
      scenario::Overrides oc = o.overrides;
      oc.variation_case = c;
      impl_->case_specs.push_back(scenario::load_scenario(o.scenario_path, oc));
      impl_->case_specs.back().controller_config = law_file;
    }
    if (o.margin_constraints) {
      const scenario::ScenarioLoop loop =
          scenario::analyze_scenario_loop(impl_->case_specs.front());
      if (!loop.linear)
        throw std::invalid_argument(file + ": law: " + loop.law +
                                    " has no linear model for the margin constraints (" +
                                    loop.why_not + ")");
      const Config reference = Config::load_file(o.margins_reference_law);
      for (scenario::ScenarioSpec s : impl_->case_specs) {
        s.controller_config = reference;
        impl_->reference_margins.push_back(margins_of(s));
      }
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

LawTuner::~LawTuner() { delete impl_; }

YAML::Node LawTuner::law_with(const std::vector<double>& values) const {
  YAML::Node n = YAML::Clone(impl_->law);
  for (size_t i = 0; i < params_.size(); ++i) set_key(n, params_[i].key, values[i]);
  return n;
}

TuneEvaluation LawTuner::evaluate(const std::vector<double>& values) const {
  TuneEvaluation e;
  const size_t n_constraints = options_.margin_constraints ? 4 * cases_.size() : 0;
  try {
    const Config law(law_with(values), options_.law_path, "");
    scenario::ScenarioSpec spec = *impl_->spec;
    spec.controller_config = law;
    const IeejBatch batch(spec, cases_);
    const BatchResult r = batch.run(impl_->record);
    e.worst_nrpe = -1e300, e.worst_rpepp = -1e300;
    for (const monitor::PesMetrics& m : r.metrics) {
      e.worst_nrpe = std::max(e.worst_nrpe, m.nrpe_3sigma_pct_tp);
      e.worst_rpepp = std::max(e.worst_rpepp, m.rpe_pp_pct_tp);
      if (!std::isfinite(m.nrpe_3sigma_pct_tp) || !std::isfinite(m.rpe_pp_pct_tp))
        e.worst_nrpe = e.worst_rpepp = NAN;
    }
    e.score = options_.objective.w_nrpe * e.worst_nrpe + options_.objective.w_rpepp * e.worst_rpepp;
    if (!std::isfinite(e.score) || e.score > kUnstableScore) e.score = kUnstableScore;
    for (size_t i = 0; i < n_constraints / 4; ++i) {
      scenario::ScenarioSpec s = impl_->case_specs[i];
      s.controller_config = law;
      const CaseMargins m = margins_of(s);
      const CaseMargins& ref = impl_->reference_margins[i];
      e.margins.push_back(m);
      e.constraints.push_back(no_worse(ref.gain_margin_db, m.gain_margin_db, true, 1.0));
      e.constraints.push_back(no_worse(ref.phase_margin_deg, m.phase_margin_deg, true, 10.0));
      e.constraints.push_back(no_worse(ref.peak_sensitivity_db, m.peak_sensitivity_db, false, 1.0));
      e.constraints.push_back(m.stable ? -1.0 : 1.0);
    }
  } catch (const std::exception&) {
    // A value the law refuses (a design it cannot make): a wall for the search.
    e.score = kUnstableScore;
    e.worst_nrpe = e.worst_rpepp = NAN;
    e.margins.assign(n_constraints / 4, CaseMargins{});
    e.constraints.assign(n_constraints, 10.0);
  }
  for (double g : e.constraints) e.max_violation = std::max(e.max_violation, g);
  return e;
}

namespace {

struct SearchState {
  const LawTuner* tuner = nullptr;
  const TuneOptions* options = nullptr;
  std::vector<double> last_z;
  TuneEvaluation last;
  int evaluations = 0, budget = 0;
  std::vector<double> best_values;
  TuneEvaluation best;
  bool have_best = false;
  const std::function<void(int, int, double)>* progress = nullptr;

  std::vector<double> values_of(const double* z, size_t n) const {
    std::vector<double> v(n);
    const auto& p = tuner->params();
    for (size_t i = 0; i < n; ++i)
      v[i] = p[i].lo + std::clamp(z[i], 0.0, 1.0) * (p[i].hi - p[i].lo);
    return v;
  }
  // The objective and the constraints come at the same z: one evaluation for both.
  const TuneEvaluation& at(const double* z, size_t n) {
    if (last_z.size() == n && std::equal(last_z.begin(), last_z.end(), z)) return last;
    last_z.assign(z, z + n);
    const std::vector<double> v = values_of(z, n);
    last = tuner->evaluate(v);
    ++evaluations;
    // Best: feasible before infeasible, then the lower score (infeasible: the smaller violation).
    const bool better =
        !have_best || (last.feasible() && !best.feasible()) ||
        (last.feasible() == best.feasible() &&
         (last.feasible() ? last.score < best.score : last.max_violation < best.max_violation));
    if (better) best = last, best_values = v, have_best = true;
    if (progress != nullptr && *progress) (*progress)(evaluations, budget, best.score);
    return last;
  }
};

double objective_cb(unsigned n, const double* z, double* grad, void* data) {
  (void)grad;  // derivative-free methods only
  auto* s = static_cast<SearchState*>(data);
  const TuneEvaluation& e = s->at(z, n);
  if (s->options->method == "bobyqa")
    return e.score + 1e3 * e.max_violation;  // exact penalty: g in dB, deg / 10
  return e.score;
}

void constraints_cb(unsigned m, double* result, unsigned n, const double* z, double* grad,
                    void* data) {
  (void)grad;
  auto* s = static_cast<SearchState*>(data);
  const TuneEvaluation& e = s->at(z, n);
  for (unsigned i = 0; i < m; ++i) result[i] = e.constraints[i];
}

std::string result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "max evals reached";
    case nlopt::MAXTIME_REACHED:
      return "max time reached";
    default:
      return "nlopt result " + std::to_string(static_cast<int>(r));
  }
}

}  // namespace

TuneResult LawTuner::tune(const std::function<void(int, int, double)>& progress) const {
  const size_t n = params_.size();
  TuneResult out;
  out.params = params_;
  out.cases = cases_;
  out.reference_margins = impl_->reference_margins;
  std::vector<double> start_values(n);
  for (size_t i = 0; i < n; ++i) start_values[i] = params_[i].before;
  out.before = evaluate(start_values);
  nlopt::srand(
      options_.seed);  // NLopt's own generator (used by its randomised methods), fixed by the seed
  Rng rng(options_.seed);
  SearchState s;
  s.tuner = this;
  s.options = &options_;
  s.budget = options_.max_evals * options_.starts;
  s.progress = &progress;
  for (int start = 0; start < options_.starts; ++start) {
    std::vector<double> z(n);
    for (size_t i = 0; i < n; ++i)
      z[i] = start == 0
                 ? std::clamp((params_[i].before - params_[i].lo) / (params_[i].hi - params_[i].lo),
                              0.0, 1.0)
                 : rng.uniform();
    nlopt::opt opt(options_.method == "cobyla" ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA,
                   static_cast<unsigned>(n));
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_min_objective(objective_cb, &s);
    if (options_.method == "cobyla" && options_.margin_constraints)
      opt.add_inequality_mconstraint(constraints_cb, &s,
                                     std::vector<double>(4 * cases_.size(), 1e-9));
    opt.set_maxeval(options_.max_evals);
    opt.set_xtol_abs(1e-5);  // 1e-5 of each parameter's range
    opt.set_initial_step(std::vector<double>(n, 0.1));
    double f = 0.0;
    try {
      out.stop_reason = result_text(opt.optimize(z, f));
    } catch (const nlopt::roundoff_limited&) {
      out.stop_reason = "roundoff limited";
    } catch (const std::runtime_error& e) {
      out.stop_reason = std::string("nlopt: ") + e.what();
    }
  }
  out.evaluations = s.evaluations;
  for (size_t i = 0; i < n; ++i) out.params[i].after = s.best_values[i];
  out.after = s.best;
  // The law's own values stay when nothing feasible beat them.
  if (!(out.after.feasible() && (!out.before.feasible() || out.after.score <= out.before.score))) {
    for (size_t i = 0; i < n; ++i) out.params[i].after = out.params[i].before;
    out.after = out.before;
  }
  return out;
}

std::string tuned_law_yaml(const LawTuner& tuner, const TuneResult& r, const TuneOptions& o,
                           const std::string& command) {
  std::vector<double> v;
  for (const TunedParam& p : r.params) v.push_back(p.after);
  std::ostringstream s;
  s << "# Tuned by `servo tune` (experiments/law_tuning.hpp, docs/tuning.md) from " << o.law_path
    << "\n";
  s << "# objective " << o.objective.text << " over " << r.cases.size() << " IEEJ cases of "
    << o.scenario_path << " (fast simulator), "
    << "method " << o.method << ", seed " << o.seed << ", " << r.evaluations << " evaluations\n";
  s << fmt::format(
      "# score {:.6g} -> {:.6g} (worst NRPE {:.6g} -> {:.6g} % TP, worst RPE p-p {:.6g} -> {:.6g} "
      "% TP)\n",
      r.before.score, r.after.score, r.before.worst_nrpe, r.after.worst_nrpe, r.before.worst_rpepp,
      r.after.worst_rpepp);
  if (o.margin_constraints)
    s << "# constrained per case: gain margin, phase margin and max |S| no worse than "
      << o.margins_reference_law << "'s\n";
  for (const TunedParam& p : r.params)
    s << fmt::format("#   {}: {} -> {} (bounds {} .. {})\n", p.key, p.before, p.after, p.lo, p.hi);
  s << "# command: " << command << "\n";
  YAML::Emitter e;
  e << tuner.law_with(v);
  s << e.c_str() << "\n";
  return s.str();
}

nlohmann::json tune_result_json(const TuneResult& r, const TuneOptions& o,
                                const std::string& command) {
  nlohmann::json params = nlohmann::json::array();
  for (const TunedParam& p : r.params)
    params.push_back(
        {{"key", p.key}, {"lo", p.lo}, {"hi", p.hi}, {"before", p.before}, {"after", p.after}});
  auto eval = [&](const TuneEvaluation& e) {
    nlohmann::json m = nlohmann::json::array();
    for (size_t i = 0; i < e.margins.size(); ++i) {
      nlohmann::json row = margins_json(e.margins[i]);
      row["case"] = r.cases[i];
      m.push_back(row);
    }
    auto num = [](double v) {
      return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
    };
    return nlohmann::json{{"score", e.score},
                          {"worst_nrpe_3sigma_pct_tp", num(e.worst_nrpe)},
                          {"worst_rpe_pp_pct_tp", num(e.worst_rpepp)},
                          {"feasible", e.feasible()},
                          {"max_violation", e.max_violation},
                          {"margins", m}};
  };
  nlohmann::json ref = nlohmann::json::array();
  for (size_t i = 0; i < r.reference_margins.size(); ++i) {
    nlohmann::json row = margins_json(r.reference_margins[i]);
    row["case"] = r.cases[i];
    ref.push_back(row);
  }
  return {{"law", o.law_path},
          {"scenario", o.scenario_path},
          {"command", command},
          {"objective", o.objective.text},
          {"method", o.method},
          {"seed", o.seed},
          {"starts", o.starts},
          {"max_evals", o.max_evals},
          {"evaluations", r.evaluations},
          {"stop_reason", r.stop_reason},
          {"cases", r.cases},
          {"params", params},
          {"margin_constraints", o.margin_constraints},
          {"margins_reference_law", o.margins_reference_law},
          {"reference_margins", ref},
          {"before", eval(r.before)},
          {"after", eval(r.after)}};
}

}  // namespace hddservo::experiments
