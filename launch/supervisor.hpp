#pragma once
// The launcher's child processes: started from an argv, reaped with their CPU time, stopped with a
// signal that escalates to SIGKILL after a grace period, and their end named the way a user looks
// it up ("exit status 1", "killed by signal Killed", SIGKILL). Also what /proc tells of a running
// child: where it may run and how the kernel schedules its threads.
#include <sys/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace hddservo::launch {

struct Child {
  std::string name;
  pid_t pid = -1;
  int status = -1;  // the wait status (waitpid(2)) once exited
  bool exited = false;
  double cpu_s = 0.0;     // user + system CPU time of the process (and its waited-for children) [s]
  int64_t ended_ns = -1;  // monotonic time at which the launcher reaped it
  bool stop_sent = false;  // the launcher asked it to stop (Supervisor::stop) before it ended

  std::optional<int> exit_code() const;  // set when it exited by itself
  std::optional<int> signal() const;     // set when a signal ended it
  bool exited_zero() const { return exit_code() == 0; }
};

// How the child starts: its stdout and stderr go to log_path (empty: the launcher's own); it enters
// the network namespace `network_namespace` (an open descriptor, -1: the launcher's) before it
// execs; and without_launch_key starts it without the launch key (common/launch_key.hpp), as a
// process outside the launch would be (the rogue publisher). Every child gets SIGTERM when the
// launcher dies.
struct SpawnOptions {
  std::string log_path;
  int network_namespace = -1;
  bool without_launch_key = false;
};

// fork + exec of argv[0] (searched in PATH); an exec that fails ends the child with exit status 127
// and the reason in its log. Throws std::runtime_error when fork fails.
pid_t spawn(const std::vector<std::string>& argv, const SpawnOptions& options = {});

// "exit status 3", "killed by signal Terminated" or "still running".
std::string describe_exit(const Child& c);
// "SIGKILL" for 9: the name a user looks up (strsignal's "Killed" is the description).
std::string signal_name(int sig);

// Every child of the launch by name, in name order.
class Supervisor {
 public:
  Child& start(const std::string& name, const std::vector<std::string>& argv,
               const SpawnOptions& options = {});
  // A child started by other code (RouDi: transport/roudi_launch.hpp), supervised from now on.
  Child& adopt(const std::string& name, pid_t pid);

  bool has(const std::string& name) const { return children_.count(name) > 0; }
  Child& operator[](const std::string& name) { return children_.at(name); }
  const std::map<std::string, Child>& children() const { return children_; }
  std::map<std::string, Child>& children() { return children_; }

  // True once the child has ended (reaped now or before); block waits for it.
  bool reap(const std::string& name, bool block = false);
  // Polls every 10 ms for up to `seconds`; true when it ended.
  bool wait_exit(const std::string& name, double seconds);
  // Sends `sig` (marking stop_sent) and waits grace_s; a child still running then gets SIGKILL.
  // Nothing is sent to a child that has ended.
  void stop(const std::string& name, int sig, double grace_s);
  // The pid of a running child, -1 when it is not there or has ended.
  pid_t running_pid(const std::string& name);

 private:
  std::map<std::string, Child> children_;
};

// One thread's scheduling, from /proc/PID/task/TID/stat: fields 19 nice, 40 rt_priority and 41
// policy, counted from the first field after the command's closing parenthesis (field 3), since the
// command may hold spaces and parentheses. Empty when the text is not a stat line.
struct ThreadScheduling {
  int policy = 0, rt_priority = 0, nice = 0;
};
std::optional<ThreadScheduling> parse_task_stat(const std::string& stat);

// Each distinct kind of a process's threads with its thread count, the most urgent first, for
// example "SCHED_FIFO 81 x1, SCHED_OTHER nice 0 x3", or "SCHED_OTHER nice -20 x1, .." for a
// spinning plant (realtime.plant_clock). "" if the process is gone.
std::string describe_scheduling(const std::vector<ThreadScheduling>& threads);
std::string describe_scheduling(pid_t pid);
// The Cpus_allowed_list of /proc/PID/status ("0-1", "0,2"); "" if the process is gone.
std::string cpus_allowed_list(pid_t pid);

}  // namespace hddservo::launch
