#include "transport/lcm_bus.hpp"

#include <poll.h>
#include <unistd.h>

#include <cstdlib>
#include <vector>

#include "common/rt_loop.hpp"
#include "hddservo/event_t.hpp"

namespace hddservo {

namespace {
std::string url_from(const char* variable, const char* fallback) {
  const char* env = std::getenv(variable);
  std::string url = env != nullptr && *env != '\0' ? env : fallback;
  if (url.rfind("udpm://", 0) == 0 && url.find("ttl=0") == std::string::npos)
    throw TransportError("LCM URL \"" + url + "\" (" + variable +
                         ") must carry ttl=0: this project never sends multicast "
                         "beyond the machine");
  return url;
}
}  // namespace

std::string lcm_url() { return url_from("HDDSERVO_LCM_URL", kDefaultLcmUrl); }
std::string observation_url() { return url_from("HDDSERVO_OBSERVE_URL", kDefaultObservationUrl); }

LcmBus::LcmBus(const std::string& process, const std::string& url, Use use)
    : url_(url), lcm_(url), buffer_(64 * 1024) {
  if (!lcm_.good())
    throw TransportError(
        process + ": cannot open LCM at " + url_ +
        " -- run it through ./servo (which gives it a private network namespace with multicast on "
        "lo), "
        "or add the route yourself: ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo");
  if (use == Use::send_only) return;
  // Receive check: publish on a private channel and wait for our own message to come back.
  const std::string probe_channel = channel::probe_prefix + std::to_string(::getpid());
  bool received = false;
  auto* sub = lcm_subscribe(
      raw(), probe_channel.c_str(),
      [](const lcm_recv_buf_t*, const char*, void* flag) { *static_cast<bool*>(flag) = true; },
      &received);
  const int64_t deadline = monotonic_ns() + 2'000'000'000;
  int64_t next_send = 0;
  // The probe is a typed message (an event_t of kind "probe"), so lcm-spy and lcm-logplayer decode
  // every channel of a run, this one too.
  hddservo::event_t probe{};
  probe.seq = -1;
  probe.process = process;
  probe.kind = "probe";
  probe.text = "receive check of the LCM bus at start-up";
  std::vector<uint8_t> probe_bytes(static_cast<size_t>(probe.getEncodedSize()));
  probe.encode(probe_bytes.data(), 0, static_cast<int>(probe_bytes.size()));
  while (!received && monotonic_ns() < deadline) {
    if (monotonic_ns() >= next_send) {
      probe.t_mono_ns = monotonic_ns();
      probe.encode(probe_bytes.data(), 0, static_cast<int>(probe_bytes.size()));
      lcm_publish(raw(), probe_channel.c_str(), probe_bytes.data(),
                  static_cast<unsigned>(probe_bytes.size()));
      next_send = monotonic_ns() + 100'000'000;
    }
    lcm_.handleTimeout(50);
  }
  lcm_unsubscribe(raw(), sub);
  if (!received)
    throw TransportError(
        process + ": LCM at " + url_ +
        " cannot receive its own multicast within 2 s. Run it through ./servo launch (a private "
        "network namespace with lo up, multicast on and 224.0.0.0/4 routed to lo), or set that up: "
        "ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo");
}

}  // namespace hddservo
