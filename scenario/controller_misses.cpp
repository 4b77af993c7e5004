#include "scenario/controller_misses.hpp"

#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/config.hpp"
#include "monitor/summary.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::scenario {
namespace {

using nlohmann::json;

constexpr int kVersion = 1;
// A half is a list of exceptions; 65,536 of each kind at about 30 bytes is 2 MB.
constexpr std::size_t kMaxHalfBytes = std::size_t{16} << 20;

constexpr plant::ControlVerdict kVerdicts[] = {
    plant::ControlVerdict::accepted,   plant::ControlVerdict::wrong_sender,
    plant::ControlVerdict::bad_key,    plant::ControlVerdict::bad_size,
    plant::ControlVerdict::not_finite, plant::ControlVerdict::stale,
    plant::ControlVerdict::duplicate,  plant::ControlVerdict::out_of_order,
    plant::ControlVerdict::future,     plant::ControlVerdict::retracting};

json identity(const std::string& part, const std::string& scenario, uint64_t seed,
              int64_t samples) {
  return {{"record", "controller_misses"}, {"part", part}, {"version", kVersion},
          {"scenario", scenario},          {"seed", seed}, {"samples", samples}};
}

[[noreturn]] void bad(const std::string& file, const std::string& field, const std::string& what) {
  throw std::runtime_error(file + ": " + field + ": " + what);
}

std::string got(const json& j, const char* key) {
  return j.contains(key) ? j[key].dump() : std::string("none");
}

// The half's text as a JSON object whose identity fits `spec`; `part` is "plant" or "controller".
json checked_half(const std::string& text, const std::string& file, const std::string& part,
                  const ScenarioSpec& spec) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw std::runtime_error(file +
                             ": expected a JSON object (a launch's record of its controller "
                             "misses)");
  if (!j.contains("record") || j["record"] != "controller_misses")
    bad(file, "record", "expected \"controller_misses\", got " + got(j, "record"));
  if (!j.contains("part") || j["part"] != part)
    bad(file, "part", "expected \"" + part + "\", got " + got(j, "part"));
  if (!j.contains("version") || j["version"] != kVersion)
    bad(file, "version", "expected " + std::to_string(kVersion) + ", got " + got(j, "version"));
  if (!j.contains("scenario") || j["scenario"] != spec.name)
    bad(file, "scenario",
        "expected \"" + spec.name + "\" (the scenario replayed), got " + got(j, "scenario"));
  if (!j.contains("seed") || !j["seed"].is_number_unsigned() ||
      j["seed"].get<uint64_t>() != spec.seed)
    bad(file, "seed",
        "expected " + std::to_string(spec.seed) + " (the scenario's seed), got " + got(j, "seed"));
  if (!j.contains("samples") || !j["samples"].is_number_integer() ||
      j["samples"].get<int64_t>() != spec.samples())
    bad(file, "samples",
        "expected " + std::to_string(spec.samples()) +
            " (the scenario's duration in samples), got " + got(j, "samples"));
  if (!j.contains("complete") || !j["complete"].is_boolean())
    bad(file, "complete", "expected true or false, got " + got(j, "complete"));
  if (!j["complete"].get<bool>())
    bad(file, "complete",
        "the record is incomplete (lost_entries " + got(j, "lost_entries") + ", ran_to_end " +
            got(j, "ran_to_end") + "): the run's misses cannot be replayed exactly");
  return j;
}

// j[key] as a list of integer tuples of `width`.
std::vector<std::vector<int64_t>> tuples(const json& j, const std::string& file, const char* key,
                                         size_t width, const char* shape) {
  if (!j.contains(key) || !j[key].is_array())
    bad(file, key, std::string("expected a list of ") + shape + ", got " + got(j, key));
  std::vector<std::vector<int64_t>> out;
  for (size_t i = 0; i < j[key].size(); ++i) {
    const json& e = j[key][i];
    const std::string where = std::string(key) + "[" + std::to_string(i) + "]";
    if (!e.is_array() || e.size() != width)
      bad(file, where, std::string("expected ") + shape + ", got " + e.dump());
    std::vector<int64_t> v;
    for (size_t c = 0; c < width; ++c) {
      if (c + 1 == width && std::string(key) == "controls") break;  // the verdict's name
      if (!e[c].is_number_integer())
        bad(file, where, std::string("expected integers in ") + shape + ", got " + e.dump());
      v.push_back(e[c].get<int64_t>());
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace

const char* verdict_name(plant::ControlVerdict v) noexcept {
  switch (v) {
    case plant::ControlVerdict::accepted:
      return "accepted";
    case plant::ControlVerdict::wrong_sender:
      return "wrong_sender";
    case plant::ControlVerdict::bad_key:
      return "bad_key";
    case plant::ControlVerdict::bad_size:
      return "bad_size";
    case plant::ControlVerdict::not_finite:
      return "not_finite";
    case plant::ControlVerdict::stale:
      return "stale";
    case plant::ControlVerdict::duplicate:
      return "duplicate";
    case plant::ControlVerdict::out_of_order:
      return "out_of_order";
    case plant::ControlVerdict::future:
      return "future";
    case plant::ControlVerdict::retracting:
      return "retracting";
  }
  return "unknown";
}

PlantMissRecorder::PlantMissRecorder(size_t capacity) {
  controls_.reserve(capacity);
  unpublished_.reserve(capacity);
}

void PlantMissRecorder::add(const IrregularControl& c) noexcept {
  if (controls_.size() < controls_.capacity())
    controls_.push_back(c);  // within capacity: no allocation
  else
    ++lost_;
}

void PlantMissRecorder::on_control(int64_t seq, int64_t last_published,
                                   plant::ControlVerdict verdict) noexcept {
  if (verdict != plant::ControlVerdict::accepted) {
    add({.seq = seq, .delivered_after = last_published, .in_force_at = -1, .verdict = verdict});
  } else if (n_awaiting_ < kMaxAwaiting) {
    awaiting_[n_awaiting_++] = {seq, last_published};
  } else {
    ++lost_;
  }
}

void PlantMissRecorder::after_tick(int64_t j, int64_t in_force, bool published) noexcept {
  // Accepted controls wait in seq order; every one at or below the control now in force came into
  // force at j (the newest of them is applied, the older ones are dropped with it, as the node's
  // promote() does).
  size_t done = 0;
  while (done < n_awaiting_ && awaiting_[done].seq <= in_force) {
    const Awaiting& a = awaiting_[done++];
    if (a.delivered_after != a.seq || j != a.seq + 1)
      add({.seq = a.seq, .delivered_after = a.delivered_after, .in_force_at = j});
  }
  for (size_t i = done; i < n_awaiting_; ++i) awaiting_[i - done] = awaiting_[i];
  n_awaiting_ -= done;
  if (published) return;
  if (!unpublished_.empty() && unpublished_.back().first + unpublished_.back().second == j)
    ++unpublished_.back().second;
  else if (unpublished_.size() < unpublished_.capacity())
    unpublished_.emplace_back(j, 1);
  else
    ++lost_;
}

ControllerMissRecord PlantMissRecorder::finish(const ScenarioSpec& spec) {
  for (size_t i = 0; i < n_awaiting_; ++i)
    add({.seq = awaiting_[i].seq, .delivered_after = awaiting_[i].delivered_after});
  n_awaiting_ = 0;
  ControllerMissRecord r;
  r.scenario = spec.name;
  r.seed = spec.seed;
  r.samples = spec.samples();
  r.unpublished = unpublished_;
  r.controls = controls_;
  std::stable_sort(
      r.controls.begin(), r.controls.end(),
      [](const IrregularControl& a, const IrregularControl& b) { return a.seq < b.seq; });
  return r;
}

ControllerMissRecorder::ControllerMissRecorder(size_t capacity) { answers_.reserve(capacity); }

void ControllerMissRecorder::on_answer(int64_t seq, int64_t superseded_total) noexcept {
  const int64_t superseded = superseded_total - counted_;
  counted_ = superseded_total;
  if (superseded <= 0) return;
  if (answers_.size() < answers_.capacity())
    answers_.push_back({seq, superseded});
  else
    ++lost_;
}

void write_plant_misses(const std::string& path, const ControllerMissRecord& r, int64_t lost,
                        bool ran_to_end) {
  json j = identity("plant", r.scenario, r.seed, r.samples);
  j["complete"] = lost == 0 && ran_to_end;
  j["lost_entries"] = lost;
  j["ran_to_end"] = ran_to_end;
  json runs = json::array();
  for (const auto& [first, length] : r.unpublished) runs.push_back({first, length});
  j["unpublished"] = runs;
  json controls = json::array();
  for (const IrregularControl& c : r.controls)
    controls.push_back({c.seq, c.delivered_after, c.in_force_at, verdict_name(c.verdict)});
  j["controls"] = controls;
  monitor::write_json(path, j);
}

void write_controller_misses(const std::string& path, const ScenarioSpec& spec,
                             const std::vector<SupersededAnswer>& answers, int64_t lost) {
  json j = identity("controller", spec.name, spec.seed, spec.samples());
  j["complete"] = lost == 0;
  j["lost_entries"] = lost;
  json list = json::array();
  for (const SupersededAnswer& a : answers) list.push_back({a.seq, a.superseded});
  j["superseded"] = list;
  monitor::write_json(path, j);
}

ControllerMissRecord parse_controller_misses(const std::string& plant_text,
                                             const std::string& plant_file,
                                             const std::string& controller_text,
                                             const std::string& controller_file,
                                             const ScenarioSpec& spec) {
  const json p = checked_half(plant_text, plant_file, "plant", spec);
  const json c = checked_half(controller_text, controller_file, "controller", spec);
  const int64_t n = spec.samples();
  ControllerMissRecord r;
  r.scenario = spec.name;
  r.seed = spec.seed;
  r.samples = n;
  int64_t end = 0;  // past the previous run
  size_t i = 0;
  for (const auto& v : tuples(p, plant_file, "unpublished", 2, "[first tick, length]")) {
    const std::string where = "unpublished[" + std::to_string(i++) + "]";
    if (v[1] < 1 || v[0] < end || v[0] + v[1] > n)
      bad(plant_file, where,
          "expected a run of at least one tick inside the run's " + std::to_string(n) +
              " samples, after the previous run and apart from it, got [" + std::to_string(v[0]) +
              ", " + std::to_string(v[1]) + "]");
    end = v[0] + v[1] + 1;
    r.unpublished.emplace_back(v[0], v[1]);
  }
  const auto control_rows =
      tuples(p, plant_file, "controls", 4, "[seq, delivered_after, in_force_at, verdict]");
  int64_t previous_seq = -1, previous_delivery = -1;
  for (i = 0; i < control_rows.size(); ++i) {
    const std::string where = "controls[" + std::to_string(i) + "]";
    const auto& v = control_rows[i];
    IrregularControl e{.seq = v[0], .delivered_after = v[1], .in_force_at = v[2]};
    if (e.seq <= previous_seq || e.seq >= n)
      bad(plant_file, where,
          "expected a seq after the previous entry's (" + std::to_string(previous_seq) +
              ") and inside the run (< " + std::to_string(n) + "), got " + std::to_string(e.seq));
    if (e.delivered_after < e.seq || e.delivered_after >= n ||
        e.delivered_after < previous_delivery)
      bad(plant_file, where,
          "delivered_after: expected a tick from the answered sample " + std::to_string(e.seq) +
              " on, not before the previous entry's, inside the run, got " +
              std::to_string(e.delivered_after));
    const std::string name =
        p["controls"][i][3].is_string() ? p["controls"][i][3].get<std::string>() : std::string();
    bool known = false;
    for (const plant::ControlVerdict k : kVerdicts)
      if (name == verdict_name(k)) e.verdict = k, known = true;
    if (!known)
      bad(plant_file, where,
          "verdict: expected one of the plant's (accepted, stale, future, ...), got " +
              p["controls"][i][3].dump());
    const bool accepted = e.verdict == plant::ControlVerdict::accepted;
    if (accepted ? e.in_force_at != -1 && (e.in_force_at <= e.delivered_after || e.in_force_at >= n)
                 : e.in_force_at != -1)
      bad(plant_file, where,
          "in_force_at: expected -1 (never) or, for an accepted control, a tick after "
          "delivered_after inside the run, got " +
              std::to_string(e.in_force_at));
    if (accepted && e.delivered_after == e.seq && e.in_force_at == e.seq + 1)
      bad(plant_file, where,
          "a regular control (taken after its sample, in force from the next): "
          "not an exception the record lists");
    previous_seq = e.seq;
    previous_delivery = e.delivered_after;
    r.controls.push_back(e);
  }
  previous_seq = -1;
  i = 0;
  for (const auto& v : tuples(c, controller_file, "superseded", 2, "[seq, superseded]")) {
    const std::string where = "superseded[" + std::to_string(i++) + "]";
    if (v[0] <= previous_seq || v[0] >= n || v[1] < 1 || v[1] > v[0])
      bad(controller_file, where,
          "expected [seq, count]: seqs increasing inside the run, 1 <= count <= seq, got [" +
              std::to_string(v[0]) + ", " + std::to_string(v[1]) + "]");
    previous_seq = v[0];
    r.superseded.push_back({v[0], v[1]});
  }
  return r;
}

ControllerMissRecord read_controller_misses(const std::string& summary_path,
                                            const ScenarioSpec& spec) {
  const json s = json::parse(
      read_checked_text(summary_path, kMaxHalfBytes,
                        "a regular JSON file (a launch's summary.json)", "a summary.json"),
      nullptr, false);
  if (s.is_discarded() || !s.is_object())
    throw std::runtime_error(summary_path + ": expected a summary.json (a JSON object)");
  if (!s.contains("scenario") || s["scenario"] != spec.name)
    bad(summary_path, "scenario",
        "expected \"" + spec.name + "\" (the scenario replayed), got " + got(s, "scenario"));
  const std::filesystem::path dir = std::filesystem::path(summary_path).parent_path();
  const std::string plant_file = (dir / kPlantMissesFile).string();
  const std::string controller_file = (dir / kControllerMissesFile).string();
  const auto text = [&](const std::string& file, const char* who) {
    if (!std::filesystem::exists(file))
      throw std::runtime_error(file + ": missing: expected the " + std::string(who) +
                               "'s record of the controller's misses beside " + summary_path +
                               " (written by a launch)");
    return read_checked_text(file, kMaxHalfBytes, "a regular JSON file (a launch's record)",
                             "a record of controller misses");
  };
  ControllerMissRecord r =
      parse_controller_misses(text(plant_file, "plant"), plant_file,
                              text(controller_file, "controller"), controller_file, spec);
  r.source = summary_path;
  return r;
}

}  // namespace hddservo::scenario
