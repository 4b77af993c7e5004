#include "transport/lcm_bus.hpp"

#include <poll.h>
#include <unistd.h>

#include <cstdlib>

#include "common/rt_loop.hpp"

namespace hddservo {

std::string lcm_url() {
  const char* env = std::getenv("HDDSERVO_LCM_URL");
  std::string url = env != nullptr && *env != '\0' ? env : kDefaultLcmUrl;
  if (url.rfind("udpm://", 0) == 0 && url.find("ttl=0") == std::string::npos)
    throw TransportError("LCM URL \"" + url + "\" (HDDSERVO_LCM_URL) must carry ttl=0: this project never sends multicast "
                         "beyond the machine");
  return url;
}

LcmBus::LcmBus(const std::string& process, const std::string& url, Use use) : url_(url), lcm_(url), buffer_(64 * 1024) {
  if (!lcm_.good())
    throw TransportError(process + ": cannot open LCM at " + url_ +
                         " -- run it through ./servo (which gives it a private network namespace with multicast on lo), "
                         "or add the route yourself: ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo");
  if (use == Use::send_only) return;
  // Receive check: publish on a private channel and wait for our own message to come back.
  const std::string probe_channel = channel::probe_prefix + std::to_string(::getpid());
  bool received = false;
  auto* sub = lcm_subscribe(
      raw(), probe_channel.c_str(), [](const lcm_recv_buf_t*, const char*, void* flag) { *static_cast<bool*>(flag) = true; },
      &received);
  const int64_t deadline = monotonic_ns() + 2'000'000'000;
  int64_t next_send = 0;
  const uint8_t probe = 1;
  while (!received && monotonic_ns() < deadline) {
    if (monotonic_ns() >= next_send) {
      lcm_publish(raw(), probe_channel.c_str(), &probe, 1);
      next_send = monotonic_ns() + 100'000'000;
    }
    lcm_.handleTimeout(50);
  }
  lcm_unsubscribe(raw(), sub);
  if (!received)
    throw TransportError(process + ": LCM at " + url_ +
                         " cannot receive its own multicast within 2 s. Run it through ./servo launch (a private "
                         "network namespace with lo up, multicast on and 224.0.0.0/4 routed to lo), or set that up: "
                         "ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo");
}

}  // namespace hddservo
