#include "launch/cpu_shield.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "monitor/summary.hpp"

namespace hddservo::launch {
namespace fs = std::filesystem;

namespace {

constexpr int kStateVersion = 1;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return "";
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

std::optional<std::string> read_trimmed(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  return trim(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()));
}

std::vector<pid_t> read_tasks(const fs::path& tasks_file) {
  std::vector<pid_t> tids;
  std::ifstream in(tasks_file);
  for (long long t; in >> t;) tids.push_back(static_cast<pid_t>(t));
  return tids;
}

// /proc/TID/stat: the command between the first '(' and the last ')', then fields 3.. (man 5 proc).
struct TaskStat {
  std::string comm;
  char state = '?';         // field 3: R, S, D, Z (a zombie: dead, not yet reaped), ...
  unsigned long flags = 0;  // field 9 (PF_*)
  long long start = -1;     // field 22, starttime [clock ticks since boot]
};
constexpr unsigned long kPfKthread = 0x00200000;  // include/linux/sched.h
std::optional<TaskStat> read_stat(const ShieldPaths& paths, pid_t tid) {
  const std::string stat = read_text(paths.proc / std::to_string(tid) / "stat");
  const size_t open = stat.find('('), close = stat.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return std::nullopt;
  TaskStat s;
  s.comm = stat.substr(open + 1, close - open - 1);
  std::istringstream rest(stat.substr(close + 1));
  std::string field;
  for (int n = 3; rest >> field; ++n)
    if (n == 3) {
      s.state = field.empty() ? '?' : field[0];
    } else if (n == 9) {
      s.flags = std::stoul(field);
    } else if (n == 22) {
      s.start = std::stoll(field);
      break;
    }
  if (s.start < 0) return std::nullopt;
  return s;
}

// The CPUs a task may run on now (Cpus_allowed_list of /proc/TID/status; a thread's id works too).
std::string read_cpus_allowed(const ShieldPaths& paths, pid_t tid) {
  std::ifstream in(paths.proc / std::to_string(tid) / "status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("Cpus_allowed_list:", 0) == 0) return trim(line.substr(18));
  return "";
}

std::string describe_errno(int err) { return std::strerror(err); }

// The IRQs of /proc/irq: number -> the names of their handlers (the folders beside smp_affinity).
std::map<int, std::string> list_irqs(const ShieldPaths& paths) {
  std::map<int, std::string> irqs;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(paths.proc / "irq", ec)) {
    const std::string n = e.path().filename().string();
    if (n.empty() || !std::all_of(n.begin(), n.end(), ::isdigit) || !e.is_directory()) continue;
    std::string name;
    std::error_code ec2;
    for (const auto& h : fs::directory_iterator(e.path(), ec2))
      if (h.is_directory()) name += (name.empty() ? "" : ",") + h.path().filename().string();
    irqs[std::stoi(n)] = name;
  }
  return irqs;
}

// One shield operation at a time on the machine (apply, restore, a guardian's, another launch's).
class StateLock {
 public:
  explicit StateLock(const ShieldPaths& paths) {
    std::error_code ec;
    fs::create_directories(paths.state_dir, ec);
    const fs::path lock = paths.state_dir / "shield.lock";
    fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw ShieldError(lock.string() + ": cannot open (" + describe_errno(errno) + ")");
    while (::flock(fd_, LOCK_EX) != 0 && errno == EINTR) {
    }
  }
  ~StateLock() { ::close(fd_); }
  StateLock(const StateLock&) = delete;
  StateLock& operator=(const StateLock&) = delete;

 private:
  int fd_ = -1;
};

std::optional<nlohmann::json> read_state(const ShieldPaths& paths,
                                         std::vector<std::string>* problems = nullptr) {
  if (!fs::exists(paths.state_file())) return std::nullopt;
  nlohmann::json s = nlohmann::json::parse(read_text(paths.state_file()), nullptr, false);
  if (!s.is_object() || s.value("version", 0) != kStateVersion) {
    if (problems != nullptr)
      problems->push_back(
          paths.state_file().string() + ": not a version " + std::to_string(kStateVersion) +
          " shield state (moved tasks are still returned, IRQ masks and affinities are not known)");
    return nlohmann::json::object();
  }
  return s;
}

bool owner_alive(const ShieldPaths& paths, const nlohmann::json& state) {
  const pid_t pid = state.value("owner_pid", -1);
  if (pid <= 0) return false;
  const auto st = read_stat(paths, pid);  // a zombie (killed, its parent not yet waited) is dead
  return st && st->state != 'Z' && st->state != 'X' &&
         st->start == state.value("owner_start", -1LL);
}

}  // namespace

std::optional<long long> task_start_time(const ShieldPaths& paths, pid_t tid) {
  const auto s = read_stat(paths, tid);
  if (!s) return std::nullopt;
  return s->start;
}

KernelOps KernelOps::real() {
  KernelOps k;
  k.write = [](const fs::path& file, const std::string& text) {
    const int fd = ::open(file.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
    if (fd < 0) return errno;
    const ssize_t n = ::write(fd, text.data(), text.size());
    const int err = n == static_cast<ssize_t>(text.size()) ? 0 : (n < 0 ? errno : EIO);
    ::close(fd);
    return err;
  };
  k.make_dir = [](const fs::path& dir) { return ::mkdir(dir.c_str(), 0755) == 0 ? 0 : errno; };
  k.remove_dir = [](const fs::path& dir) { return ::rmdir(dir.c_str()) == 0 ? 0 : errno; };
  k.set_affinity = [](pid_t tid, const std::string& cpu_list) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : parse_cpu_list(cpu_list))
      if (c < CPU_SETSIZE) CPU_SET(c, &set);
    return ::sched_setaffinity(tid, sizeof set, &set) == 0 ? 0 : errno;
  };
  return k;
}

std::vector<int> parse_cpu_list(const std::string& text) {
  std::set<int> cpus;
  std::stringstream in(trim(text));
  for (std::string part; std::getline(in, part, ',');) {
    part = trim(part);
    if (part.empty()) continue;
    const size_t dash = part.find('-');
    try {
      size_t used = 0;
      const int lo = std::stoi(part.substr(0, dash), &used);
      if (used != (dash == std::string::npos ? part.size() : dash))
        throw std::invalid_argument(part);
      int hi = lo;
      if (dash != std::string::npos) {
        hi = std::stoi(part.substr(dash + 1), &used);
        if (used != part.size() - dash - 1) throw std::invalid_argument(part);
      }
      if (lo < 0 || hi < lo) throw std::invalid_argument(part);
      for (int c = lo; c <= hi; ++c) cpus.insert(c);
    } catch (const std::logic_error&) {
      throw ShieldError("CPU list \"" + text + "\": expected numbers and ranges such as 0-2,5");
    }
  }
  return {cpus.begin(), cpus.end()};
}

std::string format_cpu_list(const std::vector<int>& cpus) {
  std::string out;
  for (size_t i = 0; i < cpus.size();) {
    size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(cpus[i]);
    if (j > i) out += '-' + std::to_string(cpus[j]);
    i = j + 1;
  }
  return out;
}

std::vector<int> parse_cpu_mask(const std::string& text) {
  // "ffffffff,00000003": 32-bit hex groups, the most significant first.
  std::vector<std::string> groups;
  std::stringstream in(trim(text));
  for (std::string g; std::getline(in, g, ',');) groups.push_back(trim(g));
  std::vector<int> cpus;
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    const std::string& g = groups[groups.size() - 1 - gi];
    if (g.empty() || g.size() > 8 || !std::all_of(g.begin(), g.end(), ::isxdigit))
      throw ShieldError("CPU mask \"" + text +
                        "\": expected hex digits in groups of 32 bits separated by commas");
    const unsigned long bits = std::stoul(g, nullptr, 16);
    for (int b = 0; b < 32; ++b)
      if (bits & (1UL << b)) cpus.push_back(static_cast<int>(gi * 32) + b);
  }
  std::sort(cpus.begin(), cpus.end());
  return cpus;
}

std::string format_cpu_mask(const std::vector<int>& cpus) {
  const int top = cpus.empty() ? 0 : *std::max_element(cpus.begin(), cpus.end());
  std::vector<unsigned long> groups(static_cast<size_t>(top / 32 + 1), 0);
  for (int c : cpus) groups[static_cast<size_t>(c / 32)] |= 1UL << (c % 32);
  std::string out;
  char buf[16];
  for (size_t i = groups.size(); i-- > 0;) {
    std::snprintf(buf, sizeof buf, i + 1 == groups.size() ? "%lx" : "%08lx", groups[i]);
    if (!out.empty()) out += ',';
    out += buf;
  }
  return out;
}

nlohmann::json ShieldReport::to_json() const {
  return {{"cpu", cpu},
          {"applied", applied},
          {"tasks_moved", tasks_moved},
          {"tasks_unmovable", tasks_unmovable},
          {"tasks_gone", tasks_gone},
          {"irqs_moved", irqs_moved},
          {"irqs_unmovable", irqs_unmovable},
          {"restored", restored},
          {"restored_at_s",
           restored_at_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(restored_at_s)},
          {"problems", problems}};
}

std::string RestoreReport::text() const {
  if (!had_state) return "no CPU shield in place: nothing to restore";
  std::ostringstream out;
  out << "restored the CPU shield" << (owner_pid > 0 ? " of pid " + std::to_string(owner_pid) : "")
      << ": " << tasks_returned << " tasks back in the root cpuset, " << affinities_restored
      << " affinities and " << irqs_restored << " CPU masks (IRQs, workqueues) written back";
  for (const auto& p : problems) out << "\n  NOT restored: " << p;
  return out.str();
}

CpuShield::CpuShield(int cpu, ShieldPaths paths, KernelOps ops, pid_t owner_pid)
    : cpu_(cpu), paths_(std::move(paths)), ops_(std::move(ops)), owner_pid_(owner_pid) {
  report_.cpu = cpu;
}

CpuShield::~CpuShield() {
  if (applied_ && !report_.restored) try {
      restore();
    } catch (...) {  // the guardian and the next launch still have the state file
    }
}

fs::path CpuShield::loop_tasks_file() const {
  return paths_.cpuset_root / kShieldLoopCpuset / "tasks";
}
fs::path CpuShield::system_tasks_file() const {
  return paths_.cpuset_root / kShieldSystemCpuset / "tasks";
}

void CpuShield::write_state(const nlohmann::json& state) const {
  try {
    monitor::write_json(paths_.state_file().string(), state);
  } catch (const std::exception& e) {
    throw ShieldError(std::string("CPU shield: ") + e.what());
  }
}

namespace {
struct Layout {
  std::vector<int> root_cpus, system_cpus;
  std::string mems;
};

Layout check_can_apply(const ShieldPaths& paths, int cpu) {
  const fs::path root = paths.cpuset_root;
  const auto cpus_text = read_trimmed(root / "cpuset.effective_cpus")
                             ? read_trimmed(root / "cpuset.effective_cpus")
                             : read_trimmed(root / "cpuset.cpus");
  if (!cpus_text || !fs::exists(root / "tasks"))
    throw ShieldError("CPU shield: no cgroup v1 cpuset hierarchy at " + root.string() +
                      " (expected its cpuset.cpus and tasks; `mount | grep cpuset`)");
  Layout l;
  l.root_cpus = parse_cpu_list(*cpus_text);
  if (std::find(l.root_cpus.begin(), l.root_cpus.end(), cpu) == l.root_cpus.end())
    throw ShieldError("CPU shield: CPU " + std::to_string(cpu) +
                      " is not in the root cpuset's CPUs (" + *cpus_text + ")");
  for (int c : l.root_cpus)
    if (c != cpu) l.system_cpus.push_back(c);
  if (l.system_cpus.empty())
    throw ShieldError("CPU shield: CPU " + std::to_string(cpu) +
                      " is the only CPU; the rest of the system needs another");
  const auto mems = read_trimmed(root / "cpuset.effective_mems")
                        ? read_trimmed(root / "cpuset.effective_mems")
                        : read_trimmed(root / "cpuset.mems");
  l.mems = mems ? *mems : "0";
  if (fs::exists(paths.state_file())) {
    const auto state = read_state(paths);
    throw ShieldError("CPU shield: one is already in place (" + paths.state_file().string() +
                      ", pid " + std::to_string(state ? state->value("owner_pid", -1) : -1) +
                      "): `servo shield --status`, and `servo shield --reset` to restore it");
  }
  for (const char* name : {kShieldSystemCpuset, kShieldLoopCpuset})
    if (fs::exists(root / name))
      throw ShieldError("CPU shield: " + (root / name).string() +
                        " exists with no state file: `servo shield --reset` removes it");
  // A user task pinned to the loop CPU alone is another run's loop (another launch's plant, a
  // cyclictest -a): the shield would force it onto the system's CPUs, where a spinner starves
  // everything else there.
  for (pid_t tid : read_tasks(root / "tasks")) {
    const auto st = read_stat(paths, tid);
    if (!st || (st->flags & kPfKthread) != 0) continue;
    if (parse_cpu_list(read_cpus_allowed(paths, tid)) == std::vector<int>{cpu})
      throw ShieldError("CPU shield: CPU " + std::to_string(cpu) + " is taken: " + st->comm + " (" +
                        std::to_string(tid) + ") is pinned to it alone (another run's loop?)");
  }
  return l;
}
}  // namespace

std::string CpuShield::plan() const {
  const Layout l = check_can_apply(paths_, cpu_);
  size_t irqs_on_cpu = 0;
  for (const auto& [irq, name] : list_irqs(paths_)) {
    const auto mask = read_trimmed(paths_.proc / "irq" / std::to_string(irq) / "smp_affinity");
    if (!mask) continue;
    const auto cpus = parse_cpu_mask(*mask);
    if (std::find(cpus.begin(), cpus.end(), cpu_) != cpus.end()) ++irqs_on_cpu;
  }
  std::ostringstream out;
  out << "CPU shield on CPU " << cpu_ << ": " << (paths_.cpuset_root / kShieldLoopCpuset).string()
      << " = CPU " << cpu_ << " (exclusive, no load balancing), "
      << (paths_.cpuset_root / kShieldSystemCpuset).string() << " = CPUs "
      << format_cpu_list(l.system_cpus) << " (exclusive); "
      << read_tasks(paths_.cpuset_root / "tasks").size()
      << " tasks of the root cpuset to move there, " << irqs_on_cpu << " IRQs with CPU " << cpu_
      << " in their affinity; state in " << paths_.state_file().string();
  return out.str();
}

const ShieldReport& CpuShield::apply() {
  if (applied_) return report_;
  StateLock lock(paths_);
  const Layout layout = check_can_apply(paths_, cpu_);
  const fs::path root = paths_.cpuset_root, system = root / kShieldSystemCpuset,
                 loop = root / kShieldLoopCpuset;
  const auto owner = read_stat(paths_, owner_pid_);

  // Everything restore needs, before the first change.
  nlohmann::json state = {
      {"version", kStateVersion},
      {"owner_pid", owner_pid_},
      {"owner_start", owner ? owner->start : -1LL},
      {"cpu", cpu_},
      {"system_cpus", format_cpu_list(layout.system_cpus)},
      {"cpuset_root", root.string()},
      {"phase", "applying"},
      {"root_sched_load_balance", read_trimmed(root / "cpuset.sched_load_balance").value_or("")},
      {"default_smp_affinity",
       read_trimmed(paths_.proc / "irq" / "default_smp_affinity").value_or("")},
      {"workqueue_cpumask", read_trimmed(paths_.workqueue_cpumask).value_or("")},
      {"irqs", nlohmann::json::array()},
      {"tasks", nlohmann::json::array()}};
  for (const auto& [irq, name] : list_irqs(paths_))
    if (const auto mask = read_trimmed(paths_.proc / "irq" / std::to_string(irq) / "smp_affinity"))
      state["irqs"].push_back({{"irq", irq}, {"name", name}, {"mask", *mask}});
  std::set<pid_t> recorded;
  auto record_tasks = [&](const std::vector<pid_t>& tids) {
    std::vector<pid_t> added;
    for (pid_t tid : tids) {
      if (recorded.count(tid)) continue;
      recorded.insert(tid);
      const auto st = read_stat(paths_, tid);
      if (!st) continue;  // already gone
      state["tasks"].push_back({{"tid", tid},
                                {"start", st->start},
                                {"comm", st->comm},
                                {"cpus", read_cpus_allowed(paths_, tid)}});
      added.push_back(tid);
    }
    return added;
  };
  std::vector<pid_t> to_move = record_tasks(read_tasks(root / "tasks"));
  write_state(state);

  try {
    auto must = [&](int err, const std::string& what) {
      if (err != 0) throw ShieldError("CPU shield: " + what + ": " + describe_errno(err));
    };
    const std::string system_cpus = format_cpu_list(layout.system_cpus),
                      loop_cpus = std::to_string(cpu_);
    must(ops_.make_dir(system), "mkdir " + system.string());
    must(ops_.write(system / "cpuset.cpus", system_cpus),
         "write " + (system / "cpuset.cpus").string());
    must(ops_.write(system / "cpuset.mems", layout.mems),
         "write " + (system / "cpuset.mems").string());
    must(ops_.write(system / "cpuset.cpu_exclusive", "1"),
         "write " + (system / "cpuset.cpu_exclusive").string());
    must(ops_.make_dir(loop), "mkdir " + loop.string());
    must(ops_.write(loop / "cpuset.cpus", loop_cpus), "write " + (loop / "cpuset.cpus").string());
    must(ops_.write(loop / "cpuset.mems", layout.mems), "write " + (loop / "cpuset.mems").string());
    must(ops_.write(loop / "cpuset.cpu_exclusive", "1"),
         "write " + (loop / "cpuset.cpu_exclusive").string());
    // One CPU needs no balancing; and with the root's off, the two cpusets are separate scheduling
    // domains: the balancer never pulls a task across.
    if (int err = ops_.write(loop / "cpuset.sched_load_balance", "0"); err != 0)
      report_.problems.push_back("loop cpuset's sched_load_balance: " + describe_errno(err));
    if (!state["root_sched_load_balance"].get<std::string>().empty())
      if (int err = ops_.write(root / "cpuset.sched_load_balance", "0"); err != 0)
        report_.problems.push_back("root cpuset's sched_load_balance: " + describe_errno(err));

    const std::string system_mask = format_cpu_mask(layout.system_cpus);
    auto without_loop_cpu = [&](const std::string& mask) -> std::optional<std::string> {
      std::vector<int> cpus = parse_cpu_mask(mask);
      if (std::find(cpus.begin(), cpus.end(), cpu_) == cpus.end()) return std::nullopt;
      cpus.erase(std::remove(cpus.begin(), cpus.end(), cpu_), cpus.end());
      return cpus.empty() ? system_mask : format_cpu_mask(cpus);
    };
    // Before the tasks: the unbound workqueues' kworkers refuse a cpuset but follow this mask, so
    // they are off the loop CPU by the time the refused tasks are sorted.
    if (const std::string wq = state["workqueue_cpumask"]; !wq.empty())
      if (const auto mask = without_loop_cpu(wq))
        if (int err = ops_.write(paths_.workqueue_cpumask, *mask); err != 0)
          report_.problems.push_back("unbound workqueues' cpumask: " + describe_errno(err));

    int unmovable_elsewhere = 0;
    auto move = [&](const std::vector<pid_t>& tids) {
      for (pid_t tid : tids) {
        const int err = ops_.write(system / "tasks", std::to_string(tid));
        if (err == 0) {
          ++report_.tasks_moved;
        } else if (err == ESRCH) {
          ++report_.tasks_gone;
        } else {
          // Only a task that can run on the loop CPU matters to the loop (ksoftirqd/0 stays on CPU
          // 0 anyway).
          const auto cpus = parse_cpu_list(read_cpus_allowed(paths_, tid));
          const auto st = read_stat(paths_, tid);
          if (std::find(cpus.begin(), cpus.end(), cpu_) != cpus.end())
            report_.tasks_unmovable.push_back((st ? st->comm : "?") + " (" + std::to_string(tid) +
                                              "): " + describe_errno(err));
          else
            ++unmovable_elsewhere;
        }
      }
    };
    move(to_move);
    // Tasks forked in the root cpuset meanwhile (by tasks not yet moved): recorded, then moved.
    for (int round = 0; round < 5; ++round) {
      const std::vector<pid_t> fresh = record_tasks(read_tasks(root / "tasks"));
      if (fresh.empty()) break;
      write_state(state);
      move(fresh);
    }
    state["tasks_unmovable_elsewhere"] = unmovable_elsewhere;

    for (const auto& irq : state["irqs"]) {
      const auto mask = without_loop_cpu(irq["mask"].get<std::string>());
      if (!mask) continue;
      const int n = irq["irq"].get<int>();
      const int err = ops_.write(paths_.proc / "irq" / std::to_string(n) / "smp_affinity", *mask);
      if (err == 0)
        ++report_.irqs_moved;
      else
        report_.irqs_unmovable.push_back(std::to_string(n) + " " + irq["name"].get<std::string>() +
                                         ": " + describe_errno(err));
    }
    if (const std::string def = state["default_smp_affinity"]; !def.empty())
      if (const auto mask = without_loop_cpu(def))
        if (int err = ops_.write(paths_.proc / "irq" / "default_smp_affinity", *mask); err != 0)
          report_.problems.push_back("default_smp_affinity: " + describe_errno(err));
    report_.applied = true;
    applied_ = true;
    state["phase"] = "applied";
    state["report"] = report_.to_json();
    write_state(state);
  } catch (...) {
    // Nothing half-applied: what was done goes back (the state file says what).
    applied_ = true;
    report_.applied = false;
    restore();
    applied_ = false;
    throw;
  }
  return report_;
}

RestoreReport CpuShield::restore() {
  RestoreReport r = restore_shield(paths_, ops_);
  if (applied_) {
    report_.restored = r.complete();
    for (const auto& p : r.problems) report_.problems.push_back("restore: " + p);
  }
  applied_ = !r.complete() && applied_;
  return r;
}

RestoreReport restore_shield(const ShieldPaths& paths, const KernelOps& ops) {
  StateLock lock(paths);
  RestoreReport r;
  const fs::path root = paths.cpuset_root;
  const std::vector<fs::path> cpusets = {root / kShieldLoopCpuset, root / kShieldSystemCpuset};
  const auto state = read_state(paths, &r.problems);
  const bool leftovers =
      std::any_of(cpusets.begin(), cpusets.end(), [](const fs::path& p) { return fs::exists(p); });
  if (!state && !leftovers) return r;
  r.had_state = true;
  if (state) r.owner_pid = state->value("owner_pid", -1);

  // Every task of both cpusets back into the root, repeated while tasks fork in them.
  auto drain = [&](bool last) {
    bool empty = true;
    for (const auto& cs : cpusets) {
      if (!fs::exists(cs)) continue;
      for (pid_t tid : read_tasks(cs / "tasks")) {
        const int err = ops.write(root / "tasks", std::to_string(tid));
        if (err == 0)
          ++r.tasks_returned;
        else if (err != ESRCH) {
          empty = false;
          if (last)
            r.problems.push_back("task " + std::to_string(tid) + " stays in " + cs.string() + ": " +
                                 describe_errno(err));
        }
      }
      if (!read_tasks(cs / "tasks").empty()) empty = false;
    }
    return empty;
  };
  for (int round = 0; round < 20 && !drain(false); ++round)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // The cpusets go first: a child cpuset's exclusive CPUs must be free before the root balances
  // again.
  for (const auto& cs : cpusets) {
    if (!fs::exists(cs)) continue;
    int err = ops.remove_dir(cs);
    for (int tries = 0; err == EBUSY && tries < 20;
         ++tries) {  // a task forked into it since the drain
      drain(tries == 19);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      err = ops.remove_dir(cs);
    }
    if (err != 0 && err != ENOENT)
      r.problems.push_back("rmdir " + cs.string() + ": " + describe_errno(err));
  }
  if (state && state->is_object() && state->contains("tasks")) {
    if (const std::string lb = state->value("root_sched_load_balance", ""); !lb.empty())
      if (read_trimmed(root / "cpuset.sched_load_balance").value_or(lb) != lb)
        if (int err = ops.write(root / "cpuset.sched_load_balance", lb); err != 0)
          r.problems.push_back("root cpuset's sched_load_balance back to " + lb + ": " +
                               describe_errno(err));
    // A moved task's affinity was set to its cpuset's CPUs by the kernel; the one it had goes back.
    // A thread id now used by another task (its start time differs) is not touched.
    for (const auto& t : (*state)["tasks"]) {
      const pid_t tid = t["tid"].get<pid_t>();
      const auto start = task_start_time(paths, tid);
      if (!start || *start != t["start"].get<long long>()) continue;
      const std::string want = t["cpus"].get<std::string>(), now = read_cpus_allowed(paths, tid);
      if (want.empty() || now.empty() || parse_cpu_list(want) == parse_cpu_list(now)) continue;
      const int err = ops.set_affinity(tid, want);
      if (err == 0)
        ++r.affinities_restored;
      else if (err != ESRCH &&
               err != EINVAL)  // EINVAL: a kernel thread that cannot be set, left as it is
        r.problems.push_back("affinity of " + t["comm"].get<std::string>() + " (" +
                             std::to_string(tid) + ") back to " + want + ": " +
                             describe_errno(err));
    }
    auto restore_mask = [&](const fs::path& file, const std::string& old, const std::string& what) {
      const auto now = read_trimmed(file);
      if (!now || old.empty() || parse_cpu_mask(*now) == parse_cpu_mask(old)) return;
      const int err = ops.write(file, old);
      if (err == 0)
        ++r.irqs_restored;
      else
        r.problems.push_back(what + " back to " + old + ": " + describe_errno(err));
    };
    for (const auto& irq : (*state)["irqs"])
      restore_mask(
          paths.proc / "irq" / std::to_string(irq["irq"].get<int>()) / "smp_affinity",
          irq["mask"].get<std::string>(),
          "IRQ " + std::to_string(irq["irq"].get<int>()) + " " + irq["name"].get<std::string>());
    restore_mask(paths.proc / "irq" / "default_smp_affinity",
                 state->value("default_smp_affinity", ""), "default_smp_affinity");
    restore_mask(paths.workqueue_cpumask, state->value("workqueue_cpumask", ""),
                 "unbound workqueues' cpumask");
  }
  std::error_code ec;
  if (r.problems.empty())
    fs::remove(paths.state_file(), ec);  // kept otherwise: --reset can try again
  return r;
}

std::optional<RestoreReport> recover_if_stale(const ShieldPaths& paths, const KernelOps& ops) {
  std::optional<nlohmann::json> state;
  {
    StateLock lock(paths);
    state = read_state(paths);
    const bool leftovers = fs::exists(paths.cpuset_root / kShieldLoopCpuset) ||
                           fs::exists(paths.cpuset_root / kShieldSystemCpuset);
    if (!state && !leftovers) return std::nullopt;
    if (state && owner_alive(paths, *state))
      throw ShieldError("CPU shield: CPU " + std::to_string(state->value("cpu", -1)) +
                        " is shielded by pid " + std::to_string(state->value("owner_pid", -1)) +
                        ", which is running (`servo shield --status`)");
  }
  return restore_shield(paths, ops);
}

pid_t start_shield_guardian(const fs::path& shield_tool) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw ShieldError(std::string("CPU shield guardian: pipe: ") + describe_errno(errno));
  const std::string tool = shield_tool.string(), owner = std::to_string(::getpid());
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw ShieldError(std::string("CPU shield guardian: fork: ") + describe_errno(err));
  }
  if (pid == 0) {
    ::dup2(fds[0],
           STDIN_FILENO);  // dup2 clears close-on-exec on the copy; the write end closes at exec
    ::setsid();
    const char* argv[] = {tool.c_str(), "--guard", owner.c_str(), nullptr};
    ::execv(argv[0], const_cast<char* const*>(argv));
    _exit(127);
  }
  ::close(fds[0]);  // fds[1] stays open until this process ends: that is the guardian's signal
  return pid;
}

std::optional<RestoreReport> guard_shield(int fd, pid_t owner, const ShieldPaths& paths,
                                          const KernelOps& ops) {
  char buf[64];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n == 0 || (n < 0 && errno != EINTR)) break;
  }
  {
    StateLock lock(paths);
    const auto state = read_state(paths);
    if (!state || state->value("owner_pid", -1) != owner) return std::nullopt;
  }
  return restore_shield(paths, ops);
}

std::string shield_status(const ShieldPaths& paths) {
  std::ostringstream out;
  const fs::path root = paths.cpuset_root;
  std::vector<std::string> problems;
  const auto state = read_state(paths, &problems);
  auto count = [&](const fs::path& cs) { return read_tasks(cs / "tasks").size(); };
  if (!state) {
    out << "no CPU shield in place (" << paths.state_file().string() << " absent)";
  } else {
    const bool alive = owner_alive(paths, *state);
    out << "CPU shield on CPU " << state->value("cpu", -1) << " ("
        << state->value("phase", std::string("?")) << ") by pid " << state->value("owner_pid", -1)
        << (alive ? ", running" : ", which is gone: `servo shield --reset` restores")
        << "\n  state: " << paths.state_file().string();
    if (state->contains("report")) {
      const auto& rep = (*state)["report"];
      out << "\n  moved: " << rep.value("tasks_moved", 0) << " tasks, "
          << rep.value("irqs_moved", 0) << " IRQs";
      for (const auto& t : rep["tasks_unmovable"])
        out << "\n  task not moved: " << t.get<std::string>();
      for (const auto& i : rep["irqs_unmovable"])
        out << "\n  IRQ not moved: " << i.get<std::string>();
    }
  }
  for (const char* cs : {kShieldLoopCpuset, kShieldSystemCpuset})
    if (fs::exists(root / cs))
      out << "\n  " << (root / cs).string() << ": CPUs "
          << read_trimmed(root / cs / "cpuset.cpus").value_or("?") << ", " << count(root / cs)
          << " tasks";
  out << "\n  root cpuset: " << count(root) << " tasks";
  for (const auto& p : problems) out << "\n  " << p;
  return out.str();
}

}  // namespace hddservo::launch
