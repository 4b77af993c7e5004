#include "transport/network_namespace.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <net/if.h>
#include <net/route.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "transport/lcm_bus.hpp"

namespace hddservo::transport {

namespace {

[[noreturn]] void fail(const std::string& step) {
  throw TransportError("private network namespace: " + step + " failed: " + std::strerror(errno));
}

sockaddr ipv4(const char* dotted) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  inet_pton(AF_INET, dotted, &a.sin_addr);
  sockaddr s{};
  std::memcpy(&s, &a, sizeof a);
  return s;
}

}  // namespace

void enter_private_loopback_namespace() {
  if (unshare(CLONE_NEWNET) != 0) fail("unshare(CLONE_NEWNET)");
  const int s = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC,
                       0);  // a control socket for the ioctls, in the new namespace
  if (s < 0) fail("socket");
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{s};
  ifreq lo{};
  std::strncpy(lo.ifr_name, "lo", IFNAMSIZ - 1);
  if (ioctl(s, SIOCGIFFLAGS, &lo) != 0) fail("reading lo's flags (SIOCGIFFLAGS)");
  lo.ifr_flags = static_cast<short>(lo.ifr_flags | IFF_UP | IFF_MULTICAST);
  if (ioctl(s, SIOCSIFFLAGS, &lo) != 0) fail("setting lo up with multicast (SIOCSIFFLAGS)");
  // ip route add 224.0.0.0/4 dev lo
  rtentry route{};
  route.rt_dst = ipv4("224.0.0.0");
  route.rt_genmask = ipv4("240.0.0.0");
  route.rt_flags = RTF_UP;
  char device[] = "lo";
  route.rt_dev = device;
  if (ioctl(s, SIOCADDRT, &route) != 0 && errno != EEXIST)
    fail("routing 224.0.0.0/4 to lo (SIOCADDRT)");
}

std::string network_namespace_of(pid_t pid) {
  std::error_code ec;
  const auto target = std::filesystem::read_symlink("/proc/" + std::to_string(pid) + "/ns/net", ec);
  return ec ? std::string() : target.string();
}

std::vector<std::string> interfaces_of(pid_t pid) {
  std::ifstream dev("/proc/" + std::to_string(pid) + "/net/dev");
  std::vector<std::string> names;
  std::string line;
  for (int header = 0; header < 2 && std::getline(dev, line); ++header) {
  }
  while (std::getline(dev, line)) {  // "    lo: 1234 ..."
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream name(line.substr(0, colon));
    std::string n;
    if (name >> n) names.push_back(n);
  }
  return names;
}

int open_network_namespace(pid_t pid) {
  const std::string path = "/proc/" + std::to_string(pid) + "/ns/net";
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw TransportError("cannot open " + path + ": " + std::strerror(errno));
  return fd;
}

void in_network_namespace(int namespace_fd, const std::function<void()>& make) {
  const int home = open_network_namespace(getpid());
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{home};
  if (setns(namespace_fd, CLONE_NEWNET) != 0) fail("entering the namespace (setns)");
  try {
    make();
  } catch (...) {
    (void)setns(home, CLONE_NEWNET);  // the first error is the one to report
    throw;
  }
  if (setns(home, CLONE_NEWNET) != 0) fail("returning to the namespace (setns)");
}

}  // namespace hddservo::transport
