#include "launch/supervisor.hpp"

#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/launch_key.hpp"
#include "common/rt_loop.hpp"

namespace hddservo::launch {
namespace fs = std::filesystem;

std::optional<int> Child::exit_code() const {
  if (exited && WIFEXITED(status)) return WEXITSTATUS(status);
  return std::nullopt;
}

std::optional<int> Child::signal() const {
  if (exited && WIFSIGNALED(status)) return WTERMSIG(status);
  return std::nullopt;
}

pid_t spawn(const std::vector<std::string>& argv, const SpawnOptions& options) {
  if (argv.empty()) throw std::runtime_error("spawn: expected a command, got an empty argv");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (!options.log_path.empty()) {
      FILE* f = std::fopen(options.log_path.c_str(), "w");
      if (f != nullptr) {
        dup2(fileno(f), STDOUT_FILENO);
        dup2(fileno(f), STDERR_FILENO);
      }
    }
    if (options.network_namespace >= 0 && setns(options.network_namespace, CLONE_NEWNET) != 0) {
      std::fprintf(stderr, "cannot enter the drive's network namespace: %s\n",
                   std::strerror(errno));
      _exit(127);
    }
    if (options.without_launch_key) unsetenv(kLaunchKeyEnv);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    std::fprintf(stderr, "cannot start %s: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  return pid;
}

std::string describe_exit(const Child& c) {
  if (!c.exited) return "still running";
  if (WIFEXITED(c.status)) return "exit status " + std::to_string(WEXITSTATUS(c.status));
  if (WIFSIGNALED(c.status))
    return std::string("killed by signal ") + strsignal(WTERMSIG(c.status));
  return "ended";
}

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

Child& Supervisor::start(const std::string& name, const std::vector<std::string>& argv,
                         const SpawnOptions& options) {
  return children_[name] = Child{.name = name, .pid = spawn(argv, options)};
}

Child& Supervisor::adopt(const std::string& name, pid_t pid) {
  return children_[name] = Child{.name = name, .pid = pid};
}

bool Supervisor::reap(const std::string& name, bool block) {
  Child& c = children_.at(name);
  if (c.exited || c.pid <= 0) return true;
  int st = 0;
  struct rusage use {};
  const pid_t r = wait4(c.pid, &st, block ? 0 : WNOHANG, &use);
  if (r != c.pid) return false;
  c.exited = true;
  c.status = st;
  c.ended_ns = monotonic_ns();
  c.cpu_s = static_cast<double>(use.ru_utime.tv_sec + use.ru_stime.tv_sec) +
            static_cast<double>(use.ru_utime.tv_usec + use.ru_stime.tv_usec) * 1e-6;
  return true;
}

bool Supervisor::wait_exit(const std::string& name, double seconds) {
  const int64_t until = monotonic_ns() + static_cast<int64_t>(seconds * 1e9);
  while (monotonic_ns() < until) {
    if (reap(name)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return reap(name);
}

void Supervisor::stop(const std::string& name, int sig, double grace_s) {
  Child& c = children_.at(name);
  if (c.pid <= 0 || reap(name)) return;
  c.stop_sent = true;
  kill(c.pid, sig);
  if (!wait_exit(name, grace_s)) {
    std::cerr << "launch: " << c.name << " did not stop within " << grace_s << " s; killing it\n";
    kill(c.pid, SIGKILL);
    reap(name, true);
  }
}

pid_t Supervisor::running_pid(const std::string& name) {
  return has(name) && !children_.at(name).exited ? children_.at(name).pid : pid_t{-1};
}

std::optional<ThreadScheduling> parse_task_stat(const std::string& stat) {
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(stat.substr(close + 1));
  std::vector<std::string> field(3);  // field[3] is the state
  for (std::string f; rest >> f;) field.push_back(f);
  if (field.size() <= 41) return std::nullopt;
  try {
    return ThreadScheduling{.policy = std::stoi(field[41]),
                            .rt_priority = std::stoi(field[40]),
                            .nice = std::stoi(field[19])};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::string describe_scheduling(const std::vector<ThreadScheduling>& threads) {
  std::map<std::pair<int, int>, int> kinds;  // (-rt_priority or nice + 100, policy) -> threads
  for (const ThreadScheduling& t : threads) {
    const bool rt = t.policy == SCHED_FIFO || t.policy == SCHED_RR;
    ++kinds[{rt ? -t.rt_priority : 100 + t.nice, t.policy}];
  }
  std::string text;
  for (const auto& [key, count] : kinds) {
    const auto [order, policy] = key;
    const std::string kind =
        policy == SCHED_FIFO ? "SCHED_FIFO " + std::to_string(-order)
        : policy == SCHED_RR ? "SCHED_RR " + std::to_string(-order)
        : policy == SCHED_OTHER
            ? "SCHED_OTHER nice " + std::to_string(order - 100)
            : "policy " + std::to_string(policy) + " nice " + std::to_string(order - 100);
    text += (text.empty() ? "" : ", ") + kind + " x" + std::to_string(count);
  }
  return text;
}

std::string describe_scheduling(pid_t pid) {
  std::vector<ThreadScheduling> threads;
  std::error_code ec;
  for (const auto& task : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream in(task.path() / "stat");
    const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (const auto t = parse_task_stat(stat)) threads.push_back(*t);
  }
  return describe_scheduling(threads);
}

std::string cpus_allowed_list(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("Cpus_allowed_list:", 0) == 0)
      return line.substr(line.find_first_not_of(" \t", 18));
  return "";
}

}  // namespace hddservo::launch
