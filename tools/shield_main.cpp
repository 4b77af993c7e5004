// hddservo_shield: `servo shield --status | --reset | --plan CPU | --run CPU -- COMMAND..` -- the
// CPU shield of real-time launches (launch/cpu_shield.hpp) by hand.
//   --status   whether a shield is in place, whose, what it moved, the tasks in each cpuset
//   --reset    restores from the state file (a launcher that died without restoring); exit 0 also
//   when
//              there was nothing to restore, 1 when something could not be put back (the state is
//              kept)
//   --plan     what a shield on CPU would do, without a change
//   --run      applies a shield on CPU, runs COMMAND with its threads in the loop cpuset, restores,
//   and
//              prints the shield's summary.json section (a measurement under the shield: cyclictest
//              -a CPU)
//   --guard    (the launcher's guardian) waits for EOF on stdin, then restores the shield of PID
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <cstring>
#include <iostream>

#include "common/rt_loop.hpp"
#include "launch/cpu_shield.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"The CPU shield of real-time launches: status, reset, plan, run"};
  bool status = false, reset = false;
  std::optional<int> plan_cpu, run_cpu, guard_pid;
  std::vector<std::string> command;
  auto* st =
      app.add_flag("--status", status, "show whether a shield is in place and what it moved");
  auto* rs =
      app.add_flag("--reset", reset, "restore from the state file (exit 0 when nothing to do)");
  auto* pl =
      app.add_option("--plan", plan_cpu, "what a shield on this CPU would do, without a change");
  auto* rn = app.add_option("--run", run_cpu, "shield this CPU while COMMAND runs in its cpuset");
  auto* gd =
      app.add_option("--guard", guard_pid,
                     "restore PID's shield once stdin reaches EOF (the launcher's guardian)");
  app.add_option("command", command, "the command of --run (after --)");
  st->excludes(rs, pl, rn, gd);
  rs->excludes(pl, rn, gd);
  pl->excludes(rn, gd);
  rn->excludes(gd);
  CLI11_PARSE(app, argc, argv);
  if (!status && !reset && !plan_cpu && !run_cpu && !guard_pid) {
    std::cerr << "servo shield: expected --status, --reset, --plan CPU or --run CPU -- COMMAND\n"
              << app.help();
    return 2;
  }
  if (run_cpu.has_value() != !command.empty()) {
    std::cerr << "servo shield: --run CPU takes a command after --, and only --run does\n";
    return 2;
  }
  try {
    if (status) {
      std::cout << launch::shield_status() << "\n";
      return 0;
    }
    if (reset) {
      const launch::RestoreReport r = launch::restore_shield();
      std::cout << r.text() << "\n";
      return r.complete() ? 0 : 1;
    }
    if (guard_pid) {
      signal(SIGINT, SIG_IGN);  // the launch's Ctrl-C is the launcher's to handle
      signal(SIGHUP, SIG_IGN);
      signal(SIGTERM, SIG_IGN);
      const auto r = launch::guard_shield(STDIN_FILENO, *guard_pid);
      if (r)
        std::cerr << "servo shield: the launcher (pid " << *guard_pid
                  << ") ended with its shield in place; " << r->text() << "\n";
      return r && !r->complete() ? 1 : 0;
    }
    // --plan and --run: a CPU the shield cannot take is a usage error (exit 2), found before any
    // change.
    const int cpu = plan_cpu ? *plan_cpu : *run_cpu;
    std::string plan;
    try {
      if (run_cpu)
        if (auto stale = launch::recover_if_stale())
          std::cerr << "servo shield: a stale shield: " << stale->text() << "\n";
      plan = launch::CpuShield(cpu).plan();
    } catch (const launch::ShieldError& e) {
      std::cerr << "servo shield: " << e.what() << "\n";
      return 2;
    }
    if (plan_cpu) {
      std::cout << plan << "\n";
      return 0;
    }
    launch::start_shield_guardian(std::filesystem::canonical("/proc/self/exe"));
    launch::CpuShield shield(*run_cpu);
    shield.apply();
    const std::string loop_tasks = shield.loop_tasks_file().string();
    setenv(kShieldCpuEnv, std::to_string(*run_cpu).c_str(), 1);
    setenv(kShieldLoopTasksEnv, loop_tasks.c_str(), 1);
    setenv(kShieldSystemTasksEnv, shield.system_tasks_file().string().c_str(), 1);
    signal(SIGINT, SIG_IGN);  // Ctrl-C stops the command; the shield is restored after it
    const pid_t child = fork();
    if (child == 0) {
      signal(SIGINT, SIG_DFL);
      // The whole command in the loop cpuset: this thread before exec, so every thread it creates
      // too.
      if (const int err = join_shield_cpuset_for(*run_cpu); err != 0) {
        std::fprintf(stderr, "servo shield: cannot join %s: %s\n", loop_tasks.c_str(),
                     std::strerror(err));
        _exit(127);
      }
      std::vector<char*> args;
      for (auto& a : command) args.push_back(a.data());
      args.push_back(nullptr);
      execvp(args[0], args.data());
      std::fprintf(stderr, "servo shield: cannot start %s: %s\n", args[0], std::strerror(errno));
      _exit(127);
    }
    int wstatus = 0;
    while (child > 0 && waitpid(child, &wstatus, 0) < 0 && errno == EINTR) {
    }
    const launch::RestoreReport r = shield.restore();
    std::cerr << r.text() << "\n";
    std::cout << nlohmann::json{{"shield", shield.report().to_json()}}.dump(2) << "\n";
    if (child < 0) return 1;
    return WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
  } catch (const std::exception& e) {
    std::cerr << "servo shield: " << e.what() << "\n";
    return 1;
  }
}
