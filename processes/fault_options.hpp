#pragma once
// `--fault SPEC` on a loop process: the loop faults of `servo stress --fault`
// (transport/fault_spec.hpp) that this process injects, passed on by the launcher. Without one the
// process runs exactly as before (no fault stage, no branch taken in the loop beyond a disabled
// check).
#include <CLI/CLI.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "common/rt_loop.hpp"
#include "scenario/scenario.hpp"
#include "transport/fault_spec.hpp"

namespace hddservo {

struct LoopFaultOptions {
  std::vector<std::string> texts;

  void add_to(CLI::App& app) {
    app.add_option("--fault", texts,
                   "inject this loop fault (servo stress --fault; README, \"Fault injection\")");
  }
  // The specs, each checked to be one this process injects; throws FaultSpecError otherwise.
  std::vector<transport::FaultSpec> parse(const std::string& process) const {
    std::vector<transport::FaultSpec> v = transport::parse_faults(texts);
    for (const auto& f : v)
      if (f.process != process || f.kind == transport::FaultKind::kill ||
          f.kind == transport::FaultKind::stop)
        throw transport::FaultSpecError("--fault '" + f.text + "': expected a fault that the " +
                                        process + " injects itself");
    return v;
  }
};

// `--inject-delay-every N --inject-delay-us D` on the controller (`servo stress`): every N-th
// answer costs D more microseconds of execution, spent busy on the loop's thread before it is sent
// (an overrun by design).
struct InjectedDelayOptions {
  int64_t every = 0, us = 0;

  void add_to(CLI::App& app) {
    app.add_option("--inject-delay-every", every,
                   "stress: every N samples, spend extra time in the loop")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--inject-delay-us", us, "stress: the extra time [us] (at most 100000)")
        ->check(CLI::Range(0, 100000));
  }
  // Real-time: busy-waits D us when sample `seq` is one of the delayed ones.
  void apply(int64_t seq) const noexcept {
    if (every <= 0 || seq % every != 0) return;
    const int64_t until = monotonic_ns() + us * 1000;
    while (monotonic_ns() < until) {
    }
  }
};

// The last sample a loop fault touches: the final two samples of a run stay clean, because the
// plant takes no control after its last sample and a held (reordered) message is released one
// sample late, so that every injected fault reaches a receiver that counts it.
inline int64_t last_faulted_seq(const scenario::ScenarioSpec& spec) { return spec.samples() - 3; }

// Sample index of a fault time [s after sample 0].
inline int64_t fault_sample(const scenario::ScenarioSpec& spec, double t_s) {
  return static_cast<int64_t>(std::llround(t_s / spec.sample_time_s));
}

}  // namespace hddservo
