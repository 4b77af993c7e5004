#include "launch/launch_shield.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>

#include "common/rt_loop.hpp"
#include "launch/run_record.hpp"

namespace hddservo::launch {

LaunchShield::LaunchShield(int loop_cpu, bool asked, std::filesystem::path shield_tool)
    : loop_cpu_(loop_cpu), asked_(asked), shield_tool_(std::move(shield_tool)) {}

void LaunchShield::start() {
  try {
    if (auto stale = recover_if_stale())
      std::cerr << "launch: a shield left by a launcher that died: " << stale->text() << "\n";
  } catch (const std::exception& e) {  // another live launch's shield: this one does not apply
    problems_.push_back(e.what());
  }
  if (!asked_ || !problems_.empty()) return;
  try {
    start_shield_guardian(shield_tool_);
  } catch (
      const std::exception& e) {  // without a guardian a SIGKILLed launcher would leave it confined
    problems_.push_back(e.what());
  }
}

void LaunchShield::before_step(const Step& step) {
  if (!asked_ || tried_ || step.placement.cpu != loop_cpu_) return;
  tried_ = true;
  if (problems_.empty()) try {
      shield_.emplace(loop_cpu_);
      shield_->apply();
      setenv(kShieldCpuEnv, std::to_string(loop_cpu_).c_str(), 1);
      setenv(kShieldLoopTasksEnv, shield_->loop_tasks_file().c_str(), 1);
      setenv(kShieldSystemTasksEnv, shield_->system_tasks_file().c_str(), 1);
      for (const auto& t : shield_->report().tasks_unmovable)
        spdlog::info("shield: stays on CPU {}: {}", loop_cpu_, t);
      for (const auto& i : shield_->report().irqs_unmovable)
        spdlog::info("shield: IRQ stays on CPU {}: {}", loop_cpu_, i);
    } catch (const std::exception& e) {
      shield_.reset();
      problems_.push_back(e.what());
    }
  if (!problems_.empty()) spdlog::warn("no CPU shield: {}", problems_.front());
}

void LaunchShield::after_stop() {
  if (!shield_ || restored_ns_ >= 0) return;
  for (const char* env : {kShieldCpuEnv, kShieldLoopTasksEnv, kShieldSystemTasksEnv}) unsetenv(env);
  shield_->restore();
  restored_ns_ = monotonic_ns();
}

void LaunchShield::add_facts(RunFacts& facts) const {
  if (!asked_) return;
  ShieldReport r = shield_ ? shield_->report() : ShieldReport{};
  r.cpu = loop_cpu_;
  if (restored_ns_ >= 0)
    r.restored_at_s = static_cast<double>(restored_ns_ - facts.launch_started_ns) * 1e-9;
  for (const auto& p : problems_) r.problems.push_back(p);
  if (!tried_ && problems_.empty())
    r.problems.push_back("not applied: the launch stopped before its first process on CPU " +
                         std::to_string(loop_cpu_));
  facts.shield = r;
}

void LaunchShield::hook_into(LaunchHooks& hooks) {
  hooks.before_step = [this](const Step& step) { before_step(step); };
  hooks.loop_stopped = [this] { after_stop(); };
  hooks.after_stop = [this] { after_stop(); };
  hooks.add_facts = [this](RunFacts& facts) { add_facts(facts); };
}

}  // namespace hddservo::launch
