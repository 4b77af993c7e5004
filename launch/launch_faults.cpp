#include "launch/launch_faults.hpp"

#include <signal.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace hddservo::launch {

namespace {

// Wall seconds since sample 0.
double seconds_since(int64_t now_ns, int64_t t0_ns) {
  return static_cast<double>(now_ns - t0_ns) * 1e-9;
}

std::string fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

FaultSchedule::FaultSchedule(std::vector<transport::FaultSpec> faults, double sample_time_s,
                             double time_scale)
    : faults_(std::move(faults)), T_(sample_time_s), scale_(time_scale) {
  for (const auto& f : faults_)
    if (f.kind == transport::FaultKind::kill || f.kind == transport::FaultKind::stop)
      actions_.push_back(Action{.spec = f, .outcome = {}});
}

bool FaultSchedule::has_process_faults() const {
  for (const auto& a : actions_)
    if (a.spec.kind != transport::FaultKind::rogue) return true;
  return false;
}

int64_t FaultSchedule::poll(int64_t now_ns, int64_t t0_ns,
                            const std::function<pid_t(const std::string&)>& pid_of) {
  t0_ns_ = t0_ns;
  int64_t next = std::numeric_limits<int64_t>::max();
  for (Action& a : actions_) {
    const int64_t at = t0_ns + static_cast<int64_t>(std::llround(a.spec.at_s * scale_ * 1e9));
    if (!a.done) {
      if (now_ns < at) {
        next = std::min(next, at);
        continue;
      }
      a.done = true;
      a.done_at_s = seconds_since(now_ns, t0_ns) / scale_;
      a.pid = pid_of(a.spec.process);
      if (a.pid <= 0) {
        a.outcome = "not running at the fault's time";
        continue;
      }
      kill(a.pid, a.spec.kind == transport::FaultKind::kill ? SIGKILL : SIGSTOP);
    }
    if (a.spec.kind == transport::FaultKind::stop && !a.resumed && a.pid > 0) {
      const int64_t until =
          at + static_cast<int64_t>(std::llround(a.spec.duration_s * scale_ * 1e9));
      if (now_ns < until) {
        next = std::min(next, until);
        continue;
      }
      kill(a.pid, SIGCONT);
      a.resumed = true;
      a.resumed_at_s = seconds_since(now_ns, t0_ns) / scale_;
    }
  }
  return next;
}

void FaultSchedule::resume_all(int64_t now_ns) {
  const int64_t t0_ns = t0_ns_;
  for (Action& a : actions_)
    if (a.spec.kind == transport::FaultKind::stop && a.done && !a.resumed && a.pid > 0) {
      kill(a.pid, SIGCONT);
      a.resumed = true;
      a.resumed_at_s = seconds_since(now_ns, t0_ns) / scale_;
    }
}

void FaultSchedule::set_outcome(const std::string& process, const std::string& outcome) {
  for (Action& a : actions_)
    if (a.spec.kind != transport::FaultKind::rogue && a.spec.process == process &&
        a.outcome.empty() && a.done)
      a.outcome = outcome;
}

std::vector<std::string> FaultSchedule::failures() const {
  std::vector<std::string> v;
  for (const Action& a : actions_) {
    if (a.spec.kind == transport::FaultKind::rogue || !a.done) continue;
    const bool is_kill = a.spec.kind == transport::FaultKind::kill;
    std::string s = "fault injected (" + a.spec.text + "): " + (is_kill ? "SIGKILL" : "SIGSTOP") +
                    " to the " + a.spec.process;
    if (a.pid > 0) s += " (pid " + std::to_string(a.pid) + ")";
    s += " at " + fixed(a.done_at_s, 3) + " s (about sample " +
         std::to_string(std::llround(a.done_at_s / T_)) + ")";
    if (!is_kill && a.resumed) s += ", SIGCONT at " + fixed(a.resumed_at_s, 3) + " s";
    if (!a.outcome.empty()) s += "; " + a.outcome;
    v.push_back(s);
  }
  return v;
}

monitor::FaultsSection FaultSchedule::section(const std::vector<hddservo::event_t>& events,
                                              const monitor::Summary& summary) const {
  monitor::FaultsSection section;
  for (const auto& f : faults_) section.specs.push_back(f.text);
  for (const Action& a : actions_) {
    if (a.spec.kind == transport::FaultKind::rogue) continue;
    monitor::FaultProcessRow p{
        .spec = a.spec.text,
        .kind = transport::to_string(a.spec.kind),
        .process = a.spec.process,
        .signal = a.spec.kind == transport::FaultKind::kill ? "SIGKILL" : "SIGSTOP",
        .at_s = a.spec.at_s,
        .done = a.done,
        .pid = a.pid,
        .outcome = a.outcome,
        .done_at_s = {},
        .about_sample = {},
        .duration_s = {},
        .resumed = {},
        .resumed_at_s = {}};
    if (a.done) {
      p.done_at_s = a.done_at_s;
      p.about_sample = std::llround(a.done_at_s / T_);
    }
    if (a.spec.kind == transport::FaultKind::stop) {
      p.duration_s = a.spec.duration_s;
      p.resumed = a.resumed;
      if (a.resumed) p.resumed_at_s = a.resumed_at_s;
    }
    section.process.push_back(p);
  }
  for (const auto& e : events) {
    if (e.kind != "fault_counts" && e.kind != "counts") continue;
    nlohmann::json j = nlohmann::json::parse(e.text, nullptr, false);
    if (!j.is_object()) continue;
    if (e.kind == "fault_counts") {
      section.injected.push_back(j);
    } else {
      section.observed[e.process] = j;  // the latest report of each process wins
    }
  }
  if (summary.messages) {
    monitor::FaultsObservedByMonitor m{
        .messages = *summary.messages,
        .monitor_lost_samples = {},
        .skipped_samples = summary.skipped_samples.value_or(monitor::Nullable<int64_t>()),
        .gap_samples = {}};
    if (summary.monitor_lost_samples) m.monitor_lost_samples = *summary.monitor_lost_samples;
    if (summary.gaps) {
      monitor::PerChannel<std::vector<monitor::SampleRun>>::fields(
          *summary.gaps, [&](const char* channel, const auto& runs) {
            int64_t n = 0;
            for (const auto& r : runs) n += r[1];
            m.gap_samples[channel] = n;
          });
    }
    section.observed["monitor"] = m;
  }
  return section;
}

}  // namespace hddservo::launch
