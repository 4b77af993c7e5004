// The split launch's relay (transport/bus_relay.hpp) between two LCM groups on two ports of this
// test's network namespace, standing in for the drive's and the host's namespaces (two buses that
// never meet): the kernel filter passes exactly the channels named, each loop channel crosses one
// way only, byte for byte, nothing comes back, and the hop's age is what the sender's stamp says.
// Runs inside tools/netns_run, as the whole suite does (multicast on lo); each test has ports of
// its own.
#include "transport/bus_relay.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

#include <nlohmann/json.hpp>

#include "common/rt_loop.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/position_t.hpp"

namespace hddservo::transport {
namespace {

std::string url(int port) { return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0"; }

struct Received {
  std::vector<std::string> channels;
  std::vector<std::vector<uint8_t>> bytes;
};

void record_all(LcmBus& bus, Received& into) {
  lcm_subscribe(
      bus.raw(), "HDD_.*",
      [](const lcm_recv_buf_t* rbuf, const char* ch, void* r) {
        auto* got = static_cast<Received*>(r);
        if (channel::is_probe(ch)) return;
        got->channels.emplace_back(ch);
        const auto* b = static_cast<const uint8_t*>(rbuf->data);
        got->bytes.emplace_back(b, b + rbuf->data_size);
      },
      &into);
}

template <typename Msg>
std::vector<uint8_t> encoded(const Msg& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

void publish(LcmBus& bus, const char* ch, const std::vector<uint8_t>& bytes) {
  ASSERT_EQ(lcm_publish(bus.raw(), ch, bytes.data(), static_cast<unsigned>(bytes.size())), 0);
}

// The datagrams queued on a port's receive socket, by channel (the name after LCM's 8-byte header).
std::vector<std::string> queued_channels(const RelayPort& port) {
  std::vector<std::string> names;
  std::vector<uint8_t> d(65536);
  for (int tries = 0; tries < 50; ++tries) {
    const ssize_t n = recv(port.receive_fd(), d.data(), d.size(), MSG_DONTWAIT);
    if (n < 0) {
      usleep(2000);
      continue;
    }
    names.emplace_back(reinterpret_cast<const char*>(d.data() + 8));
  }
  return names;
}

TEST(BusRelay, TheKernelFilterPassesExactlyTheNamedChannels) {
  LcmBus node("node", url(7781));
  const RelayPort port(url(7781), {channel::control, channel::plant_reset});
  const std::vector<uint8_t> payload(40, 0x5A);
  for (const char* ch : {"HDD_CONTROL", "HDD_CONTROLX", "HDD_CONTRO", "HDD_REFERENCE",
                         "HDD_PLANT_RESET", "XDD_CONTROL"})
    publish(node, ch, payload);
  EXPECT_EQ(queued_channels(port), (std::vector<std::string>{"HDD_CONTROL", "HDD_PLANT_RESET"}));
}

// A datagram that is not a whole LCM message (not "LC02": a fragment "LC03", or anything else) is
// dropped by the filter even when a named channel sits where a short message's name would: only the
// first sent, a short message on a named channel, is queued. Sent raw to the group (ttl 0, loopback
// of this namespace).
TEST(BusRelay, TheKernelFilterDropsWhatIsNotAShortLcmMessageWhateverItCarries) {
  const RelayPort port(url(7787), {channel::control});
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  const unsigned char ttl = 0, loop = 1;
  ASSERT_EQ(setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl), 0);
  ASSERT_EQ(setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop), 0);
  sockaddr_in group{};
  group.sin_family = AF_INET;
  group.sin_port = htons(7787);
  ASSERT_EQ(inet_pton(AF_INET, "239.255.76.67", &group.sin_addr), 1);
  auto datagram = [](const char magic[4], const char* name) {
    std::vector<uint8_t> d(8 + std::strlen(name) + 1 + 16, 0x5A);
    std::memcpy(d.data(), magic, 4);
    std::memset(d.data() + 4, 0, 4);  // sequence number
    std::memcpy(d.data() + 8, name, std::strlen(name) + 1);
    return d;
  };
  for (const auto& d : {datagram("LC02", "HDD_CONTROL"), datagram("LC03", "HDD_CONTROL"),
                        datagram("XXXX", "HDD_CONTROL"), datagram("LC02", "HDD_CONTROLS")}) {
    ASSERT_EQ(
        sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&group), sizeof group),
        static_cast<ssize_t>(d.size()));
  }
  close(fd);
  EXPECT_EQ(queued_channels(port), (std::vector<std::string>{"HDD_CONTROL"}));
}

TEST(BusRelay, EachLoopChannelCrossesOneWayByteForByteAndNothingComesBack) {
  LcmBus host("host", url(7771)), drive("drive", url(7772));
  Received on_host, on_drive;
  record_all(host, on_host);
  record_all(drive, on_drive);
  RelayPort host_port(url(7771), BusRelay::channels_from(BusRelay::Direction::host_to_drive));
  RelayPort drive_port(url(7772), BusRelay::channels_from(BusRelay::Direction::drive_to_host));
  BusRelay relay(host_port, drive_port);

  hddservo::position_t y{};
  y.seq = 41;
  y.sender_id = 1;
  y.t_mono_ns = monotonic_ns() - 2'000'000;  // published 2 ms ago
  y.position = 1000.25;
  const std::vector<uint8_t> y_bytes = encoded(y);
  hddservo::control_t u{};
  u.seq = 41;
  u.sender_id = 2;
  u.t_mono_ns = monotonic_ns();
  u.n_u = 1;
  u.u[0] = -0.125;
  const std::vector<uint8_t> u_bytes = encoded(u);
  hddservo::event_t go{};
  go.process = "launch";
  go.kind = "go";
  publish(drive, channel::position, y_bytes);
  publish(host, channel::control, u_bytes);
  // The host's own traffic that the drive has no use for, and a control on the drive (a rogue
  // there): neither crosses.
  publish(host, channel::event, encoded(go));
  publish(host, channel::reference, u_bytes);
  publish(drive, channel::control, u_bytes);
  // Pumped until the four messages the host expects and the three the drive expects are in (10 s at
  // most: a loaded machine delays the datagrams, it does not lose them on lo), then 200 ms more, in
  // which nothing else may come: an echo or a second copy would arrive in it.
  auto pump_for = [&](int64_t until_ns, bool stop_when_all_in) {
    while (monotonic_ns() < until_ns) {
      relay.pump(5);
      while (host.handle_timeout(0) > 0) {
      }
      while (drive.handle_timeout(0) > 0) {
      }
      if (stop_when_all_in && on_host.channels.size() >= 4 && on_drive.channels.size() >= 3) return;
    }
  };
  pump_for(monotonic_ns() + 10'000'000'000, true);
  const int64_t all_in_ns = monotonic_ns();
  pump_for(monotonic_ns() + 200'000'000, false);

  // The host has its own three and the position, once, with the bytes the plant sent.
  std::vector<std::string> host_got = on_host.channels;
  std::sort(host_got.begin(), host_got.end());
  EXPECT_EQ(host_got, (std::vector<std::string>{channel::control, channel::event, channel::position,
                                                channel::reference}));
  for (size_t i = 0; i < on_host.channels.size(); ++i)
    if (on_host.channels[i] == channel::position) {
      EXPECT_EQ(on_host.bytes[i], y_bytes);
    }
  // The drive has its position and its own control, and the host's control, once, byte for byte.
  ASSERT_EQ(on_drive.channels.size(), 3u);
  int controls = 0;
  for (size_t i = 0; i < on_drive.channels.size(); ++i)
    if (on_drive.channels[i] == channel::control) {
      ++controls;
      EXPECT_EQ(on_drive.bytes[i], u_bytes);
    }
  EXPECT_EQ(controls, 2);
  const nlohmann::json counts = nlohmann::json::parse(relay.counts_json());
  EXPECT_EQ(counts["drive_to_host"]["HDD_POSITION"], 1);
  EXPECT_EQ(counts["host_to_drive"]["HDD_CONTROL"], 1)
      << "a drive-side control is no host-to-drive traffic";
  EXPECT_EQ(counts["drive_to_host"]["HDD_EVENT"], 0)
      << "a host event is not sent to the drive, nor back";
  EXPECT_EQ(counts["send_failures"], 0);
  EXPECT_EQ(counts["unforwarded"], 0);
  // The hop's age is what the sender's stamp says: the position's at least its 2 ms since
  // publication, the control's at least 0, and neither more than the time from its stamp until
  // every message was in (the relay measured it before then), however slowly a loaded machine
  // delivered them.
  ASSERT_EQ(relay.position_age().count(), 1);
  EXPECT_GE(relay.position_age().max_ns(), 2'000'000);
  EXPECT_LE(relay.position_age().max_ns(), all_in_ns - y.t_mono_ns);
  EXPECT_EQ(relay.position_age().max_seq(), 41);
  ASSERT_EQ(relay.control_age().count(), 1);
  EXPECT_GE(relay.control_age().max_ns(), 0);
  EXPECT_LE(relay.control_age().max_ns(), all_in_ns - u.t_mono_ns)
      << "the control was stamped just before it was sent";
}

// Garbage on the position channel is forwarded as it came (the relay is a wire: the controller
// refuses it) but gives no age; a channel name without its NUL is forwarded nowhere and counted.
TEST(BusRelay, GarbageIsForwardedUntouchedAndGivesNoAge) {
  LcmBus host("host", url(7773)), drive("drive", url(7774));
  Received on_host;
  record_all(host, on_host);
  RelayPort host_port(url(7773), BusRelay::channels_from(BusRelay::Direction::host_to_drive));
  RelayPort drive_port(url(7774), BusRelay::channels_from(BusRelay::Direction::drive_to_host));
  BusRelay relay(host_port, drive_port);
  const std::vector<uint8_t> garbage(40, 0xA5);
  publish(drive, channel::position, garbage);
  for (int i = 0; i < 40; ++i) {
    relay.pump(5);
    while (host.handle_timeout(0) > 0) {
    }
  }
  ASSERT_EQ(on_host.bytes.size(), 1u);
  EXPECT_EQ(on_host.bytes[0], garbage);
  EXPECT_EQ(relay.position_age().count(), 0);
  EXPECT_EQ(relay.count(0).forwarded, 1);
}

}  // namespace
}  // namespace hddservo::transport
