#pragma once
// The CPU shield (launch/cpu_shield.hpp) in a launch, through the launch's hooks
// (launch/launcher.hpp):
//   start()      at the launch's start, whatever the launch: a shield left by a launcher that died
//   goes
//                back (recover_if_stale); for a shielded launch, the guardian (hddservo_shield
//                --guard) that restores this launcher's shield however it ends
//   before_step  applied before the first step placed on the loop CPU (the plant's; a controller
//                configured onto it comes earlier): the processes started before it leave that CPU
//                with every other task, and the ones after learn the cpusets from the environment
//                (common/rt_loop.hpp, kShieldCpuEnv), so that each loop thread joins the loop's
//                cpuset
//   loop_stopped restored as soon as the plant and the controller have exited, before the observers
//   are
//                stopped (a clean end, a failure, an interruption): with the shield still in place
//                they would stop, and the monitor would write its summary, on the CPUs that hold
//                the whole machine's load
//   after_stop   restored at the latest once every process has stopped (a no-op when done already)
//   add_facts    summary.json's `shield` (launch/run_record.hpp): the report, or nullopt when not
//   asked
// A shield that cannot be applied (not root, no cgroup v1 cpuset, another live launch's shield) is
// a warning and shield.problems, not a failed launch.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "launch/cpu_shield.hpp"
#include "launch/launcher.hpp"

namespace hddservo::launch {

class LaunchShield {
 public:
  // asked: the launch is real-time and realtime.shield holds (the scenario's, or
  // --shield/--no-shield); shield_tool: hddservo_shield, the guardian.
  LaunchShield(int loop_cpu, bool asked, std::filesystem::path shield_tool);
  void start();
  void before_step(const Step& step);
  void after_stop();
  void add_facts(RunFacts& facts) const;
  // before_step, after_stop and add_facts as the launch's hooks (this object must outlive the
  // launch); start() is the caller's, before the run folder is made.
  void hook_into(LaunchHooks& hooks);

 private:
  int loop_cpu_;
  bool asked_;
  std::filesystem::path shield_tool_;
  bool tried_ = false;        // apply was tried (once per launch)
  int64_t restored_ns_ = -1;  // CLOCK_MONOTONIC when it was restored
  std::optional<CpuShield> shield_;
  std::vector<std::string> problems_;
};

}  // namespace hddservo::launch
