#include "transport/fault_spec.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>

namespace hddservo::transport {

namespace {

const char* const kGrammar =
    "kill:PROC@T, stop:PROC@T+D, drop|dup|reorder:CHANNEL:RATE[:seed=N], nan-control:every=N, "
    "future-control:every=N, "
    "rogue:control:count=N[:kind=mixed|negative-count|future-no-ahead][@T], "
    "rogue:position:count=N[:kind=spoof|nan][@T], stuck-sensor@T+D or glitch@T:tracks=N";

[[noreturn]] void fail(const std::string& text, const std::string& what) {
  throw FaultSpecError("--fault '" + text + "': expected " + what);
}

double number(const std::string& text, const std::string& field, const std::string& s,
              const char* what) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno != 0 || !std::isfinite(v))
    fail(text, std::string(what) + " for " + field + ", got '" + s + "'");
  return v;
}

int64_t positive_integer(const std::string& text, const std::string& field, const std::string& s) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno != 0 || v < 1)
    fail(text, "a positive integer for " + field + ", got '" + s + "'");
  return v;
}

// "KEY=VALUE" with the given key; returns VALUE.
std::string keyed(const std::string& text, const std::string& part, const std::string& key) {
  if (part.rfind(key + "=", 0) != 0) fail(text, key + "=VALUE, got '" + part + "'");
  return part.substr(key.size() + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      parts.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  return parts;
}

// "T" or "T+D" after an '@': the time [s] (>= 0) and the duration [s] (> 0) when `with_duration`.
void when(const std::string& text, const std::string& s, bool with_duration, FaultSpec& f) {
  const auto plus = s.find('+');
  if (with_duration != (plus != std::string::npos))
    fail(text, with_duration ? "@T+D (a time and a duration in seconds), got '@" + s + "'"
                             : "@T (a time in seconds), got '@" + s + "'");
  f.at_s = number(text, "the time T", s.substr(0, plus), "a number of seconds");
  if (f.at_s < 0.0) fail(text, "a time T >= 0 s, got " + s.substr(0, plus));
  if (with_duration) {
    f.duration_s = number(text, "the duration D", s.substr(plus + 1), "a number of seconds");
    if (f.duration_s <= 0.0) fail(text, "a duration D > 0 s, got " + s.substr(plus + 1));
  }
}

const std::map<std::string, std::pair<HotChannel, const char*>>& channels() {
  // Each hot channel with its one publisher, where the fault stage sits.
  static const std::map<std::string, std::pair<HotChannel, const char*>> m{
      {"position", {HotChannel::position, "plant"}},
      {"control", {HotChannel::control, "controller"}},
      {"reference", {HotChannel::reference, "refgen"}}};
  return m;
}

}  // namespace

const char* to_string(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::kill:
      return "kill";
    case FaultKind::stop:
      return "stop";
    case FaultKind::drop:
      return "drop";
    case FaultKind::duplicate:
      return "dup";
    case FaultKind::reorder:
      return "reorder";
    case FaultKind::nan_control:
      return "nan-control";
    case FaultKind::future_control:
      return "future-control";
    case FaultKind::rogue:
      return "rogue";
    case FaultKind::stuck_sensor:
      return "stuck-sensor";
    case FaultKind::glitch:
      return "glitch";
  }
  return "?";
}

FaultSpec parse_fault(const std::string& text) {
  FaultSpec f;
  f.text = text;
  const auto head_end = text.find_first_of(":@");
  const std::string head = text.substr(0, head_end);
  const std::string rest = head_end == std::string::npos ? "" : text.substr(head_end + 1);
  const char sep = head_end == std::string::npos ? '\0' : text[head_end];

  if (head == "kill" || head == "stop") {
    f.kind = head == "kill" ? FaultKind::kill : FaultKind::stop;
    const auto at = rest.find('@');
    if (sep != ':' || at == std::string::npos)
      fail(text, head + ":PROCESS@T" + (head == "stop" ? "+D" : std::string()));
    f.process = rest.substr(0, at);
    if (f.process != "plant" && f.process != "controller" && f.process != "refgen" &&
        f.process != "monitor" && f.process != "bridge" && f.process != "relay")
      fail(text, "a process among plant, controller, refgen, monitor, bridge and relay, got '" +
                     f.process + "'");
    when(text, rest.substr(at + 1), f.kind == FaultKind::stop, f);
    return f;
  }
  if (head == "drop" || head == "dup" || head == "reorder") {
    f.kind = head == "drop"  ? FaultKind::drop
             : head == "dup" ? FaultKind::duplicate
                             : FaultKind::reorder;
    const std::vector<std::string> parts = split(rest, ':');
    if (sep != ':' || parts.size() < 2 || parts.size() > 3)
      fail(text, head + ":CHANNEL:RATE[:seed=N]");
    const auto ch = channels().find(parts[0]);
    if (ch == channels().end())
      fail(text, "a channel among position, control and reference, got '" + parts[0] + "'");
    f.channel = ch->second.first;
    f.process = ch->second.second;
    f.rate = number(text, "the rate", parts[1], "a probability");
    if (!(f.rate > 0.0 && f.rate <= 1.0)) fail(text, "a rate in (0, 1], got " + parts[1]);
    if (parts.size() == 3) {
      const std::string s = keyed(text, parts[2], "seed");
      errno = 0;
      char* end = nullptr;
      f.seed = std::strtoull(s.c_str(), &end, 10);
      if (s.empty() || s[0] == '-' || end != s.c_str() + s.size() || errno != 0)
        fail(text, "a non-negative integer for seed, got '" + s + "'");
      f.has_seed = true;
    }
    return f;
  }
  if (head == "nan-control" || head == "future-control") {
    f.kind = head == "nan-control" ? FaultKind::nan_control : FaultKind::future_control;
    f.process = "controller";
    if (sep != ':') fail(text, head + ":every=N");
    f.every = positive_integer(text, "every", keyed(text, rest, "every"));
    return f;
  }
  if (head == "rogue") {
    f.kind = FaultKind::rogue;
    f.process = "rogue";
    f.at_s = 0.5;
    const auto at = rest.find('@');
    const std::vector<std::string> parts = split(rest.substr(0, at), ':');
    if (sep != ':' || parts.size() < 2 || parts.size() > 3)
      fail(text, "rogue:control:count=N[:kind=K][@T] or rogue:position:count=N[:kind=K][@T]");
    if (parts[0] != "control" && parts[0] != "position")
      fail(text, "the channel control (the plant's input) or position (the controller's), got '" +
                     parts[0] + "'");
    f.channel = parts[0] == "control" ? HotChannel::control : HotChannel::position;
    f.count = positive_integer(text, "count", keyed(text, parts[1], "count"));
    // The rogue's --kind (tools/rogue_main.cpp): on control mixed (the default), negative-count or
    // future-no-ahead; on position spoof (the default: +50 tracks, the next seq) or nan.
    f.rogue_kind = f.channel == HotChannel::control ? "mixed" : "spoof-position";
    if (parts.size() == 3) {
      const std::string kind = keyed(text, parts[2], "kind");
      if (f.channel == HotChannel::control) {
        if (kind != "mixed" && kind != "negative-count" && kind != "future-no-ahead")
          fail(text, "kind mixed, negative-count or future-no-ahead, got '" + kind + "'");
        f.rogue_kind = kind;
      } else {
        if (kind != "spoof" && kind != "nan")
          fail(text, "kind spoof or nan on position, got '" + kind + "'");
        f.rogue_kind = kind + "-position";
      }
    }
    if (at != std::string::npos) when(text, rest.substr(at + 1), false, f);
    return f;
  }
  if (head == "stuck-sensor") {
    f.kind = FaultKind::stuck_sensor;
    f.process = "plant";
    if (sep != '@') fail(text, "stuck-sensor@T+D");
    when(text, rest, true, f);
    return f;
  }
  if (head == "glitch") {
    f.kind = FaultKind::glitch;
    f.process = "plant";
    const auto colon = rest.find(':');
    if (sep != '@' || colon == std::string::npos) fail(text, "glitch@T:tracks=N");
    when(text, rest.substr(0, colon), false, f);
    f.offset = number(text, "tracks", keyed(text, rest.substr(colon + 1), "tracks"),
                      "a number of output units");
    if (f.offset == 0.0) fail(text, "a non-zero offset for tracks, got 0");
    return f;
  }
  fail(text, std::string("one of ") + kGrammar);
}

std::vector<FaultSpec> parse_faults(const std::vector<std::string>& texts) {
  std::vector<FaultSpec> v;
  for (const auto& t : texts) v.push_back(parse_fault(t));
  return v;
}

void check_faults(const std::vector<FaultSpec>& faults, double duration_s, bool has_bridge,
                  bool has_relay) {
  double rates[kHotChannelCount] = {};
  for (const FaultSpec& f : faults) {
    const bool timed = f.kind == FaultKind::kill || f.kind == FaultKind::stop ||
                       f.kind == FaultKind::rogue || f.kind == FaultKind::stuck_sensor ||
                       f.kind == FaultKind::glitch;
    if (timed && f.at_s >= duration_s)
      throw FaultSpecError("--fault '" + f.text + "': expected a time before the run's end (" +
                           std::to_string(duration_s) + " s), got " + std::to_string(f.at_s) +
                           " s");
    if (f.kind == FaultKind::rogue &&
        f.at_s + 1e-3 * static_cast<double>(f.count) + 0.2 > duration_s)
      throw FaultSpecError("--fault '" + f.text +
                           "': expected the rogue's messages (one per ms from T) to end 0.2 s "
                           "before the run does (" +
                           std::to_string(duration_s) + " s)");
    if (f.process == "bridge" && !has_bridge)
      throw FaultSpecError("--fault '" + f.text +
                           "': expected a process of this launch: the bridge runs only "
                           "when the hot channels are on shm");
    if (f.process == "relay" && !has_relay)
      throw FaultSpecError("--fault '" + f.text +
                           "': expected a process of this launch: the relay runs only in a "
                           "split launch (--split)");
    if (f.kind == FaultKind::drop || f.kind == FaultKind::duplicate ||
        f.kind == FaultKind::reorder) {
      double& sum = rates[static_cast<int>(f.channel)];
      sum += f.rate;
      if (sum > 1.0 + 1e-12)
        throw FaultSpecError(
            "--fault '" + f.text + "': expected the drop, dup and reorder rates of channel " +
            lcm_channel_name(f.channel) + " to sum to at most 1, got " + std::to_string(sum));
    }
  }
}

std::vector<std::string> faults_for(const std::vector<FaultSpec>& faults,
                                    const std::string& process) {
  std::vector<std::string> v;
  for (const FaultSpec& f : faults)
    if (f.process == process && f.kind != FaultKind::kill && f.kind != FaultKind::stop)
      v.push_back(f.text);
  return v;
}

}  // namespace hddservo::transport
