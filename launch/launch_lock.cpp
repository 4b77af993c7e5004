#include "launch/launch_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>

namespace hddservo::launch {
namespace fs = std::filesystem;

namespace {

// FNV-1a, 64 bit: a stable file name for a folder path (std::hash may differ between builds).
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string read_all(int fd) {
  std::string text;
  char buf[512];
  off_t at = 0;
  for (ssize_t n; (n = pread(fd, buf, sizeof buf, at)) > 0; at += n)
    text.append(buf, static_cast<size_t>(n));
  return text;
}

// "key value" lines of a lock file.
std::map<std::string, std::string> fields(const std::string& text) {
  std::map<std::string, std::string> f;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    const size_t space = line.find(' ');
    if (space != std::string::npos) f[line.substr(0, space)] = line.substr(space + 1);
    start = end + 1;
  }
  return f;
}

struct Lock {
  std::string file;  // lock file path
  std::string what;  // "CPU 1" or "the output folder DIR"
  std::string mine;  // this launch's use of it, for the message
};

}  // namespace

std::string default_lock_dir() {
  if (const char* env = std::getenv("HDDSERVO_LOCK_DIR"); env != nullptr && *env != '\0')
    return env;
  std::error_code ec;
  fs::create_directories("/run/hddservo", ec);
  if (!ec && access("/run/hddservo", W_OK) == 0) return "/run/hddservo";
  return (fs::temp_directory_path() / "hddservo-locks").string();
}

std::vector<RtClaim> rt_claims(const scenario::ScenarioSpec& spec, bool split) {
  const auto& r = spec.realtime;
  std::vector<RtClaim> claims{{"plant", r.plant.cpu, r.plant.priority},
                              {"controller", r.controller.cpu, r.controller.priority},
                              {"refgen", r.refgen.cpu, r.refgen.priority},
                              {"monitor", r.monitor.cpu, r.monitor.priority}};
  if (split) claims.push_back({"relay", r.relay.cpu, r.relay.priority});
  return claims;
}

LaunchLocks::LaunchLocks(const std::vector<RtClaim>& claims, const std::string& out_dir,
                         const std::string& scenario, const std::string& lock_dir) {
  std::error_code ec;
  fs::create_directories(lock_dir, ec);
  if (ec)
    throw std::runtime_error("cannot create the lock folder " + lock_dir + ": " + ec.message());
  // One lock per CPU (in CPU order, so two launches never wait on each other crosswise), then the
  // folder.
  std::map<int, std::string> cpus;
  for (const auto& c : claims)
    if (c.cpu >= 0 && c.priority > 0)
      cpus[c.cpu] += (cpus[c.cpu].empty() ? "" : ", ") + c.process + " at SCHED_FIFO " +
                     std::to_string(c.priority);
  std::vector<Lock> locks;
  for (const auto& [cpu, use] : cpus)
    locks.push_back(
        {lock_dir + "/cpu" + std::to_string(cpu) + ".lock", "CPU " + std::to_string(cpu), use});
  const std::string out_abs = fs::weakly_canonical(fs::absolute(out_dir)).string();
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a(out_abs)));
  locks.push_back(
      {lock_dir + "/out-" + hash + ".lock", "the output folder " + out_abs, "its output"});

  const std::string record =
      "pid " + std::to_string(getpid()) + "\nout " + out_abs + "\nscenario " + scenario + "\n";
  for (const Lock& l : locks) {
    const int fd = open(l.file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      release();
      throw std::runtime_error("cannot open the lock file " + l.file + ": " + std::strerror(errno));
    }
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      std::map<std::string, std::string> owner = fields(read_all(fd));
      close(fd);
      release();
      if (err != EWOULDBLOCK)
        throw std::runtime_error("cannot lock " + l.file + ": " + std::strerror(err));
      const std::string pid = owner.count("pid") ? owner["pid"] : "unknown (it is starting)";
      std::string msg = l.what + " is taken by another launch: pid " + pid;
      if (owner.count("out")) msg += ", output " + owner["out"];
      if (owner.count("scenario")) msg += ", scenario " + owner["scenario"];
      msg += " (lock " + l.file + "). This launch wants it for " + l.mine + ". ";
      msg += l.file.find("/cpu") != std::string::npos
                 ? "Two launches' real-time loops on one CPU take turns and both miss deadlines. "
                   "Wait for it to "
                   "end, stop it (kill " +
                       pid +
                       "), or give this scenario other CPUs (realtime: { plant: { cpu: N } }) "
                       "or --no-rt."
                 : "Wait for it to end or choose another --out.";
      throw LaunchBusy(msg);
    }
    // Ours now: say who holds it (the previous owner's record, if any, is stale).
    if (ftruncate(fd, 0) != 0 ||
        pwrite(fd, record.data(), record.size(), 0) != static_cast<ssize_t>(record.size())) {
      close(fd);
      release();
      throw std::runtime_error("cannot write the lock file " + l.file + ": " +
                               std::strerror(errno));
    }
    fds_.push_back(fd);
  }
}

void LaunchLocks::release() noexcept {
  for (int fd : fds_) close(fd);  // closing the only descriptor drops the flock
  fds_.clear();
}

LaunchLocks::~LaunchLocks() { release(); }

LaunchLocks launch_locks_or_exit(const scenario::ScenarioSpec& spec, const std::string& out_dir,
                                 const std::string& scenario_path, bool realtime, bool split) {
  try {
    return LaunchLocks(realtime ? rt_claims(spec, split) : std::vector<RtClaim>{}, out_dir,
                       scenario_path);
  } catch (const LaunchBusy& e) {
    std::cerr << "servo launch: refused: " << e.what() << "\n";
    std::exit(3);
  } catch (const std::exception& e) {
    std::cerr << "servo launch: " << e.what() << "\n";
    std::exit(2);
  }
}

}  // namespace hddservo::launch
