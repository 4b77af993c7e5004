#pragma once
// The launcher's side of `servo stress --fault` (transport/fault_spec.hpp, README "Fault
// injection"): it carries out the process faults (SIGKILL, SIGSTOP + SIGCONT) at their times (the
// rogue publisher it starts with the launch: it waits for its sample itself), records what really
// happened, and after the run writes summary.json's `faults` section from that record and from the
// processes' reports (their "counts" and "fault_counts" events):
//   faults.specs       the specs as given
//   faults.process     per kill / stop: process, pid, signal, at_s asked, done_at_s (run seconds
//   after
//                      sample 0, by the launcher's clock), about_sample, resumed_at_s (stop),
//                      outcome (how it ended)
//   faults.injected    what each injector reports it did (the fault stage's counts, NaN / future
//   controls,
//                      the sensor faults, the rogue's messages)
//   faults.observed    what the receivers counted: plant and controller by cause (their "counts"
//                      events), monitor (summary.json's messages, gaps and monitor_lost_samples)
// A process fault always fails the run (passed false, a failure naming the process, the signal and
// the time); a loop fault fails it only when its effects break the run's own rules.
#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hddservo/event_t.hpp"
#include "monitor/summary_record.hpp"
#include "transport/fault_spec.hpp"

namespace hddservo::launch {

class FaultSchedule {
 public:
  // Fault times are run time [s after sample 0]; a run at realtime.time_scale s lasts s times
  // longer on the wall, so the launcher acts at t0 + s * T_fault (and `about_sample` divides by s *
  // T).
  FaultSchedule(std::vector<transport::FaultSpec> faults, double sample_time_s, double time_scale);

  // Does what is due at `now_ns`, sample 0 being at t0_ns. pid_of(name) gives a running child's pid
  // (or -1). Returns the time [ns] of the next action (or INT64_MAX when nothing is left).
  int64_t poll(int64_t now_ns, int64_t t0_ns,
               const std::function<pid_t(const std::string&)>& pid_of);
  // SIGCONT to every process still stopped (the run is ending).
  void resume_all(int64_t now_ns);
  // Once the processes are reaped: how each targeted one ended.
  void set_outcome(const std::string& process, const std::string& outcome);

  bool has_process_faults() const;
  const std::vector<transport::FaultSpec>& faults() const { return faults_; }
  // summary.json's faults section from the record and the events the launcher collected.
  monitor::FaultsSection section(const std::vector<hddservo::event_t>& events,
                                 const monitor::Summary& summary) const;
  // One failure text per process fault carried out ("fault injected: SIGKILL to the controller
  // ...").
  std::vector<std::string> failures() const;

 private:
  struct Action {
    transport::FaultSpec spec;
    pid_t pid = -1;
    bool done = false, resumed = false;
    double done_at_s = 0.0, resumed_at_s = 0.0;
    std::string outcome;
  };
  std::vector<transport::FaultSpec> faults_;
  std::vector<Action> actions_;
  double T_;           // sample time [s of run time]
  double scale_;       // wall seconds per run second
  int64_t t0_ns_ = 0;  // sample 0, as the last poll() had it
};

}  // namespace hddservo::launch
