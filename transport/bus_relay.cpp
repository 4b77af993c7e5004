#include "transport/bus_relay.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>

#include "common/rt_loop.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/position_t.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::transport {

namespace {

constexpr uint32_t kShortMagic = 0x4c433032;  // "LC02": an LCM datagram holding one whole message
constexpr uint32_t kUdpHeaderBytes =
    8;  // a UDP socket's filter sees the datagram from its UDP header
constexpr uint32_t kChannelOffset = 8;  // after the magic and the sequence number

// A 4-, 2- or 1-byte big-endian value: a BPF load's width.
uint32_t big_endian(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

// A stamped message holds its seq and its sender's publication time (message_arrays.hpp: wire_seq).
constexpr size_t kStampedBytes = kWireSentOffset + 8;

nlohmann::json age_json(const LatencyHistogram& h) {
  return {{"count", h.count()},
          {"p50", h.quantile_ns(0.5)},
          {"p99", h.quantile_ns(0.99)},
          {"max", h.max_ns()},
          {"max_seq", h.max_seq()}};
}

[[noreturn]] void fail(const std::string& what) {
  throw TransportError("relay: " + what + ": " + std::strerror(errno));
}

// udpm://GROUP:PORT?options -> the group's address (ttl=0 is lcm_url()'s rule, checked there).
sockaddr_in group_of(const std::string& url) {
  const std::string prefix = "udpm://";
  const size_t colon = url.find(':', prefix.size()), query = url.find('?');
  sockaddr_in a{};
  a.sin_family = AF_INET;
  if (url.rfind(prefix, 0) != 0 || colon == std::string::npos ||
      inet_pton(AF_INET, url.substr(prefix.size(), colon - prefix.size()).c_str(), &a.sin_addr) !=
          1)
    throw TransportError("relay: expected an LCM URL udpm://GROUP:PORT?ttl=0, got \"" + url + "\"");
  const int port = std::atoi(
      url.substr(colon + 1, query == std::string::npos ? std::string::npos : query - colon - 1)
          .c_str());
  if (port <= 0 || port > 65535)
    throw TransportError("relay: no port in the LCM URL \"" + url + "\"");
  a.sin_port = htons(static_cast<uint16_t>(port));
  return a;
}

}  // namespace

std::vector<sock_filter> lcm_channel_filter(const std::vector<std::string>& channels) {
  // Per channel: compare its name and NUL in 4-, 2- and 1-byte loads; on a mismatch jump to the
  // next channel's first load. Jumps are forward and relative (jt/jf count instructions after this
  // one).
  std::vector<std::vector<sock_filter>> blocks;
  for (const std::string& name : channels) {
    std::string bytes = name;
    bytes.push_back('\0');
    std::vector<sock_filter> block;
    for (size_t at = 0; at < bytes.size();) {
      const size_t left = bytes.size() - at;
      const int width = left >= 4 ? 4 : left >= 2 ? 2 : 1;
      const uint16_t size = width == 4 ? BPF_W : width == 2 ? BPF_H : BPF_B;
      const uint32_t k = big_endian(reinterpret_cast<const uint8_t*>(bytes.data()) + at, width);
      block.push_back(BPF_STMT(BPF_LD | size | BPF_ABS,
                               kUdpHeaderBytes + kChannelOffset + static_cast<uint32_t>(at)));
      block.push_back(BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, k, 0, 0));  // jf filled below
      at += static_cast<size_t>(width);
    }
    block.push_back(BPF_STMT(BPF_RET | BPF_K, 0xFFFFFFFFu));  // the whole datagram
    for (size_t i = 1; i < block.size(); i += 2)
      if (BPF_CLASS(block[i].code) == BPF_JMP)
        block[i].jf = static_cast<uint8_t>(block.size() - i - 1);
    blocks.push_back(block);
  }
  std::vector<sock_filter> program{BPF_STMT(BPF_LD | BPF_W | BPF_ABS, kUdpHeaderBytes),
                                   BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, kShortMagic, 0, 0)};
  size_t body = 0;
  for (const auto& b : blocks) body += b.size();
  program[1].jf = static_cast<uint8_t>(body);  // not "LC02": to the drop at the end
  for (const auto& b : blocks) program.insert(program.end(), b.begin(), b.end());
  program.push_back(BPF_STMT(BPF_RET | BPF_K, 0));  // no channel matched: drop
  if (body > 255) throw TransportError("relay: too many channels for one filter");
  return program;
}

RelayPort::RelayPort(const std::string& lcm_url, const std::vector<std::string>& channels)
    : group_(group_of(lcm_url)) {
  receive_fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  send_fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (receive_fd_ < 0 || send_fd_ < 0) fail("socket");
  // The filter before the bind: no datagram of another channel is ever queued.
  std::vector<sock_filter> program = lcm_channel_filter(channels);
  sock_fprog fprog{static_cast<unsigned short>(program.size()), program.data()};
  if (setsockopt(receive_fd_, SOL_SOCKET, SO_ATTACH_FILTER, &fprog, sizeof fprog) != 0)
    fail("SO_ATTACH_FILTER");
  const int on = 1;
  setsockopt(receive_fd_, SOL_SOCKET, SO_REUSEADDR, &on,
             sizeof on);  // beside the LCM instances on the port
  setsockopt(receive_fd_, SOL_SOCKET, SO_REUSEPORT, &on, sizeof on);
  const int buffer = 2 << 20;  // as lcm_bus.hpp's recv_buf_size: about 100 ms of the loop's traffic
  setsockopt(receive_fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  sockaddr_in any{};
  any.sin_family = AF_INET;
  any.sin_port = group_.sin_port;
  any.sin_addr.s_addr = htonl(INADDR_ANY);
  if (bind(receive_fd_, reinterpret_cast<const sockaddr*>(&any), sizeof any) != 0)
    fail("bind to the LCM port");
  ip_mreq membership{};
  membership.imr_multiaddr = group_.sin_addr;
  membership.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(receive_fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof membership) != 0)
    fail("joining the LCM group (IP_ADD_MEMBERSHIP; is 224.0.0.0/4 routed to lo?)");
  const unsigned char ttl = 0,
                      loop = 1;  // never off the machine; delivered to the namespace's own sockets
  if (setsockopt(send_fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0)
    fail("IP_MULTICAST_TTL 0");
  if (setsockopt(send_fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0)
    fail("IP_MULTICAST_LOOP");
}

RelayPort::~RelayPort() {
  if (receive_fd_ >= 0) close(receive_fd_);
  if (send_fd_ >= 0) close(send_fd_);
}

bool RelayPort::send(const uint8_t* datagram, size_t size) noexcept {
  return sendto(send_fd_, datagram, size, 0, reinterpret_cast<const sockaddr*>(&group_),
                sizeof group_) == static_cast<ssize_t>(size);
}

std::vector<std::string> BusRelay::channels_from(Direction direction) {
  std::vector<std::string> v;
  for (const Route& r : kRoutes)
    if (r.direction == direction) v.emplace_back(r.channel);
  return v;
}

BusRelay::BusRelay(RelayPort& host, RelayPort& drive)
    : host_(host), drive_(drive), buffers_(kBatch * kDatagramMax) {}

void BusRelay::forward(const uint8_t* datagram, size_t size, RelayPort& to, Direction direction,
                       int64_t now_ns) {
  // The filter passed only "LC02" datagrams of this side's channels; the route is found by name.
  const auto* name = reinterpret_cast<const char*>(datagram + kChannelOffset);
  const size_t name_room = size > kChannelOffset ? size - kChannelOffset : 0;
  const size_t name_length = strnlen(name, name_room);
  size_t route = kRoutes.size();
  if (name_length < name_room)  // a name with its NUL inside the datagram
    for (size_t i = 0; i < kRoutes.size(); ++i)
      if (kRoutes[i].direction == direction && std::strcmp(kRoutes[i].channel, name) == 0)
        route = i;
  if (route == kRoutes.size()) {
    ++unforwarded_;
    return;
  }
  RouteCount& c = counts_[route];
  if (to.send(datagram, size))
    ++c.forwarded;
  else
    ++c.send_failures;
  // The hop's age, for the two messages the loop waits on, when the bytes are of their type.
  const uint8_t* message = datagram + kChannelOffset + name_length + 1;
  const size_t message_size = size - (kChannelOffset + name_length + 1);
  if (message_size < kStampedBytes) return;
  const uint64_t fingerprint = wire_u64(message);
  LatencyHistogram* age =
      fingerprint == static_cast<uint64_t>(hddservo::position_t::getHash())  ? &position_age_
      : fingerprint == static_cast<uint64_t>(hddservo::control_t::getHash()) ? &control_age_
                                                                             : nullptr;
  if (age != nullptr)
    age->record(now_ns - static_cast<int64_t>(wire_u64(message + kWireSentOffset)),
                wire_seq(message, static_cast<int>(message_size)));
}

int BusRelay::forward_all(RelayPort& from, RelayPort& to, Direction direction, int64_t now_ns) {
  std::array<mmsghdr, kBatch> headers{};
  std::array<iovec, kBatch> vectors{};
  int total = 0;
  for (;;) {
    for (int i = 0; i < kBatch; ++i) {
      vectors[i] = {buffers_.data() + static_cast<size_t>(i) * kDatagramMax, kDatagramMax};
      headers[i] = {};
      headers[i].msg_hdr.msg_iov = &vectors[i];
      headers[i].msg_hdr.msg_iovlen = 1;
    }
    const int n = recvmmsg(from.receive_fd(), headers.data(), kBatch, MSG_DONTWAIT, nullptr);
    if (n <= 0) return total;
    for (int i = 0; i < n; ++i) {
      if (headers[i].msg_hdr.msg_flags & MSG_TRUNC) {  // over 64 kB: not a small message
        ++unforwarded_;
        continue;
      }
      forward(buffers_.data() + static_cast<size_t>(i) * kDatagramMax, headers[i].msg_len, to,
              direction, now_ns);
    }
    total += n;
    if (n < kBatch) return total;
  }
}

int BusRelay::pump(int timeout_ms) {
  pollfd fds[2] = {{host_.receive_fd(), POLLIN, 0}, {drive_.receive_fd(), POLLIN, 0}};
  const int ready = poll(fds, 2, timeout_ms);
  if (ready <= 0) return ready;
  const int64_t now = monotonic_ns();
  int forwarded = 0;
  if (fds[1].revents & POLLIN)
    forwarded += forward_all(drive_, host_, Direction::drive_to_host, now);
  if (fds[0].revents & POLLIN)
    forwarded += forward_all(host_, drive_, Direction::host_to_drive, now);
  return forwarded;
}

void BusRelay::drain(int quiet_ms, int max_ms) {
  const int64_t give_up = monotonic_ns() + int64_t{max_ms} * 1'000'000;
  int64_t quiet_since = monotonic_ns();
  while (monotonic_ns() < give_up && monotonic_ns() - quiet_since < int64_t{quiet_ms} * 1'000'000)
    if (pump(1) > 0) quiet_since = monotonic_ns();
}

std::string BusRelay::counts_json(int64_t loop_allocations) const {
  nlohmann::json routes = nlohmann::json::object();
  int64_t failures = 0;
  for (size_t i = 0; i < kRoutes.size(); ++i) {
    const char* way =
        kRoutes[i].direction == Direction::drive_to_host ? "drive_to_host" : "host_to_drive";
    routes[way][kRoutes[i].channel] = counts_[i].forwarded;
    failures += counts_[i].send_failures;
  }
  routes["send_failures"] = failures;
  routes["unforwarded"] = unforwarded_;
  routes["allocations"] = loop_allocations;
  routes["position_age_ns"] = age_json(position_age_);
  routes["control_age_ns"] = age_json(control_age_);
  return routes.dump();
}

}  // namespace hddservo::transport
