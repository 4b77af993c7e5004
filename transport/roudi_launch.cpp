#include "transport/roudi_launch.hpp"

#include <sys/prctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "common/rt_loop.hpp"

namespace hddservo {

std::string roudi_config_toml() {
  return "[general]\n"
         "version = 1\n"
         "\n"
         "[[segment]]\n"
         "\n"
         "[[segment.mempool]]\n"
         "size = 256\n"
         "count = 8192\n"
         "\n"
         "[[segment.mempool]]\n"
         "size = 512\n"
         "count = 4096\n"
         "\n"
         "[[segment.mempool]]\n"
         "size = 2048\n"
         "count = 2048\n";
}

RoudiNamespace start_roudi(const std::string& out_dir) {
  const std::string config = out_dir + "/roudi.toml";
  const std::string log = out_dir + "/roudi.log";
  {
    std::ofstream f(config);
    f << roudi_config_toml();
    if (!f) throw std::runtime_error("cannot write " + config);
  }
  // The shell reads the config before it mounts the private /tmp over a folder the config may be
  // in, then execs RouDi in place (same pid: the launcher's handle on the namespaces). Monitoring
  // is off: the launcher, not RouDi, watches the processes, and RouDi must never kill one.
  const char* script =
      "set -e; cfg=$(cat \"$1\"); "
      "mount -t tmpfs -o size=256m,mode=1777 hddservo_shm /dev/shm; "
      "mount -t tmpfs -o size=16m,mode=1777 hddservo_tmp /tmp; "
      "printf '%s\\n' \"$cfg\" > /tmp/roudi.toml; "
      "exec iox-roudi -c /tmp/roudi.toml -m off -l warning";
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (FILE* f = std::fopen(log.c_str(), "w"); f != nullptr) {
      dup2(fileno(f), STDOUT_FILENO);
      dup2(fileno(f), STDERR_FILENO);
    }
    std::vector<const char*> args{"unshare", "--ipc", "--mount",      "--propagation",
                                  "private", "--",    "sh",           "-c",
                                  script,    "roudi", config.c_str(), nullptr};
    execvp(args[0], const_cast<char* const*>(args.data()));
    std::fprintf(stderr, "cannot start unshare/iox-roudi: %s\n", std::strerror(errno));
    _exit(127);
  }
  return {pid};
}

bool wait_roudi_ready(const RoudiNamespace& roudi, double timeout_s,
                      const std::function<bool()>& died) {
  // /proc/PID/root resolves paths in that process's mount namespace.
  const std::string socket = "/proc/" + std::to_string(roudi.pid) + "/root/tmp/roudi";
  const int64_t until = monotonic_ns() + static_cast<int64_t>(timeout_s * 1e9);
  struct stat st {};
  while (monotonic_ns() < until) {
    if (died()) return false;
    if (::stat(socket.c_str(), &st) == 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace hddservo
