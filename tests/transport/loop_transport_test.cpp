// The hot-channel transports (transport/loop_transport.hpp) hold the same contract: the bytes
// published on a channel arrive unchanged, in order, at that channel's subscribers only; a message
// of the wrong type is counted, not handed on; and over shared memory a subscriber that falls more
// than its queue behind loses the oldest messages, and says so, while the publisher never waits.
//
// The shm tests start a RouDi of their own in private IPC and mount namespaces (as `servo launch`
// does); each test's body runs in a child process that joins them (they need root, as the
// integration tests do). The test process itself never joins: a joined process sees RouDi's private
// /tmp in place of its own, and a multithreaded one (iceoryx's runtime starts threads) cannot setns
// back, so every later test of the binary run as one process would find /tmp empty.
#include "transport/loop_transport.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "common/cpu_window.hpp"
#include "common/rt_loop.hpp"
#include "transport/hot_channel_intake.hpp"
#include "transport/message_arrays.hpp"
#include "transport/observation_bridge.hpp"
#include "transport/roudi_launch.hpp"
#include "transport/shm_transport.hpp"
#include "transport/translators.hpp"

namespace hddservo::transport {
namespace {

std::vector<uint8_t> encoded(const hddservo::position_t& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

hddservo::position_t position(int64_t seq) {
  hddservo::position_t m{};
  m.seq = seq;
  m.sender_id = kPlant;
  m.position = 1000.0 + 0.125 * static_cast<double>(seq);
  return m;
}

// The test process's mount namespace as it was before any test ran (static initialisation), for the
// check that the shm tests leave it so.
ino_t mount_namespace_inode() {
  struct stat st {};
  return ::stat("/proc/self/ns/mnt", &st) == 0 ? st.st_ino : 0;
}
const ino_t kMountNamespaceAtStart = mount_namespace_inode();

// One RouDi per test suite, in namespaces of its own, stopped when the suite ends (and with the
// process: PDEATHSIG). Each test's body runs in_launch_namespaces().
class ShmTransportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("hdd_shm_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    roudi_ = start_roudi(dir_);
    ASSERT_TRUE(wait_roudi_ready(
        roudi_, 10.0, [&] { return waitpid(roudi_.pid, nullptr, WNOHANG) == roudi_.pid; }))
        << "RouDi did not start: " << dir_ << "/roudi.log";
  }
  static void TearDownTestSuite() {
    if (roudi_.pid > 0) {
      ::kill(roudi_.pid, SIGTERM);
      ::waitpid(roudi_.pid, nullptr, 0);
      roudi_.pid = -1;
    }
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  // Runs `body` in a child process that joins RouDi's namespaces and registers with it, as a
  // launch's loop process does. The child's own gtest prints its failures; any makes it exit
  // non-zero, which fails the test here.
  template <class Body>
  static void in_launch_namespaces(Body&& body) {
    std::fflush(nullptr);  // nothing buffered may be written twice
    const pid_t child = fork();
    ASSERT_GE(child, 0) << std::strerror(errno);
    if (child == 0) {
      int rc = 0;
      try {
        setenv(kShmNamespaceEnv, std::to_string(roudi_.pid).c_str(), 1);
        prepare_process_transport(TransportKind::shm, "transport_test_" + std::to_string(getpid()));
        body();
        rc = ::testing::Test::HasFailure() ? 1 : 0;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "the test's child process threw: %s\n", e.what());
        rc = 2;
      }
      std::fflush(nullptr);
      std::exit(rc);  // exit, not _exit: iceoryx's runtime deregisters from RouDi
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "the test's body failed in its child process (its failures are printed above), status "
        << status;
  }
  static inline std::string dir_;
  static inline RoudiNamespace roudi_;
};

// The shm tests leave the test process in the mount namespace it started in, with its own /tmp: a
// file made there before a shm test is still there after it (a binary run as one process runs later
// tests on it).
TEST_F(ShmTransportTest, TheTestProcessKeepsItsOwnMountNamespaceAndTmp) {
  const std::filesystem::path marker =
      std::filesystem::temp_directory_path() / ("hdd_shm_marker_" + std::to_string(getpid()));
  { std::ofstream(marker) << "here"; }
  in_launch_namespaces([&] {
    EXPECT_FALSE(std::filesystem::exists(marker)) << "the child sees RouDi's private /tmp";
    const auto sub = make_loop_transport(TransportKind::shm, "sub");
  });
  EXPECT_NE(kMountNamespaceAtStart, 0u);
  EXPECT_EQ(mount_namespace_inode(), kMountNamespaceAtStart)
      << "the test process left its mount namespace";
  EXPECT_TRUE(std::filesystem::exists(marker)) << marker << " hidden after a shm test";
  std::error_code ignored;
  std::filesystem::remove(marker, ignored);
}

TEST_F(ShmTransportTest, BytesArriveUnchangedInOrderOnTheirChannelOnly) {
  in_launch_namespaces([&] {
    const auto pub = make_loop_transport(TransportKind::shm, "pub");
    const auto sub = make_loop_transport(TransportKind::shm, "sub");
    std::vector<std::vector<uint8_t>> got_position, got_control;
    sub->subscribe(HotChannel::position,
                   [&](const uint8_t* d, int n) { got_position.emplace_back(d, d + n); });
    sub->subscribe(HotChannel::control,
                   [&](const uint8_t* d, int n) { got_control.emplace_back(d, d + n); });
    pub->advertise(HotChannel::position);
    ASSERT_TRUE(pub->wait_for_subscribers(5.0));
    pub->advertise(HotChannel::reference);
    EXPECT_FALSE(pub->wait_for_subscribers(0.2)) << "nobody subscribes to references";
    EXPECT_TRUE(sub->wait_for_subscriptions(5.0)) << "acknowledged, with or without a publisher";
    for (int k = 0; k < 5; ++k) ASSERT_TRUE(pub->publish(HotChannel::position, position(k)));
    ASSERT_TRUE(pub->publish(HotChannel::reference, position(99)));
    int handled = 0;
    for (int tries = 0; tries < 100 && handled < 5; ++tries) handled += sub->dispatch(10'000'000);
    ASSERT_EQ(got_position.size(), 5u);
    for (int k = 0; k < 5; ++k)
      EXPECT_EQ(got_position[static_cast<size_t>(k)], encoded(position(k))) << k;
    EXPECT_TRUE(got_control.empty());
    EXPECT_EQ(sub->dispatch(0), 0) << "the reference went to nobody";
  });
}

TEST_F(ShmTransportTest, ASubscriberFartherBehindThanItsQueueLosesTheOldestAndSaysSo) {
  in_launch_namespaces([&] {
    const auto pub = make_loop_transport(TransportKind::shm, "pub");
    const auto sub = make_loop_transport(TransportKind::shm, "sub");
    std::vector<int64_t> seqs;  // -1: the loss report, in the stream
    hddservo::position_t m{};
    sub->subscribe(HotChannel::position, [&](const uint8_t* d, int n) {
      ASSERT_TRUE(decode_checked(m, d, n));
      seqs.push_back(m.seq);
    });
    sub->report_losses(HotChannel::position, [&] { seqs.push_back(-1); });
    pub->advertise(HotChannel::position);
    ASSERT_TRUE(pub->wait_for_subscribers(5.0));
    EXPECT_EQ(sub->dispatch(0), 0);
    EXPECT_TRUE(seqs.empty()) << "no loss reported before one happened";
    for (int k = 0; k < 300; ++k)
      ASSERT_TRUE(pub->publish(HotChannel::position, position(k))) << "the publisher never waits";
    EXPECT_EQ(sub->dispatch(0), 256);  // iceoryx's queue: the newest 256 of 300
    ASSERT_EQ(seqs.size(), 257u);
    EXPECT_EQ(seqs.front(), -1) << "the loss comes first: seqs 0 to 43 went before 44";
    EXPECT_EQ(seqs[1], 300 - 256);
    EXPECT_EQ(seqs.back(), 299);
    for (int k = 300; k < 302; ++k) ASSERT_TRUE(pub->publish(HotChannel::position, position(k)));
    EXPECT_EQ(sub->dispatch(0), 2);
    EXPECT_EQ(seqs.back(), 301);
    EXPECT_EQ(std::count(seqs.begin(), seqs.end(), -1), 1) << "the report is cleared once made";
  });
}

// A queue that overflows while it is being drained (the reader is slow, the publisher fast) is
// reported where the loss is, not at the next drain: here handling seq 0 of a full queue publishes
// 44 more, of which 43 push out seqs 1 to 43, the oldest still queued. The stream is then 0, the
// loss, 44, ..., 299, so a reader counting the seq gap after a loss finds all 43. (Read before the
// drain only, the flag put the report after 299, where the gap was already passed.)
TEST_F(ShmTransportTest, AnOverflowDuringADrainIsReportedWhereTheMessagesWereLost) {
  in_launch_namespaces([&] {
    const auto pub = make_loop_transport(TransportKind::shm, "pub");
    const auto sub = make_loop_transport(TransportKind::shm, "sub");
    std::vector<int64_t> seqs;
    hddservo::position_t m{};
    sub->subscribe(HotChannel::position, [&](const uint8_t* d, int n) {
      ASSERT_TRUE(decode_checked(m, d, n));
      seqs.push_back(m.seq);
      if (m.seq == 0) {
        for (int k = 256; k < 300; ++k)
          ASSERT_TRUE(pub->publish(HotChannel::position, position(k)));
      }
    });
    sub->report_losses(HotChannel::position, [&] { seqs.push_back(-1); });
    pub->advertise(HotChannel::position);
    ASSERT_TRUE(pub->wait_for_subscribers(5.0));
    for (int k = 0; k < 256; ++k)
      ASSERT_TRUE(pub->publish(HotChannel::position, position(k)));  // the queue, full
    EXPECT_EQ(sub->dispatch(0), 1 + 256);
    std::vector<int64_t> expected{0, -1};
    for (int64_t k = 44; k < 300; ++k) expected.push_back(k);
    EXPECT_EQ(seqs, expected);
  });
}

TEST_F(ShmTransportTest, DispatchWaitsForItsTimeoutWhenNothingComes) {
  in_launch_namespaces([&] {
    const auto sub = make_loop_transport(TransportKind::shm, "sub");
    sub->subscribe(HotChannel::control, [](const uint8_t*, int) {});
    const int64_t t0 = monotonic_ns();
    EXPECT_EQ(sub->dispatch(30'000'000), 0);
    EXPECT_GE(monotonic_ns() - t0, 30'000'000);
  });
}

// The typed subscription the nodes use: a message of another type is counted and not handed on.
void expect_wrong_type_is_counted(LoopTransport* pub, LoopTransport* sub) {
  std::atomic<int64_t> wrong_type{0};
  int controls = 0;
  HotSubscription<hddservo::control_t, ControlAnswer> s(*sub, HotChannel::control, wrong_type,
                                                        [&](const ControlAnswer&) { ++controls; });
  pub->advertise(HotChannel::control);
  ASSERT_TRUE(pub->wait_for_subscribers(5.0));
  ASSERT_TRUE(
      pub->publish(HotChannel::control, position(1)));  // a position_t on the control channel
  hddservo::control_t c{};
  c.n_u = 1;
  ASSERT_TRUE(pub->publish(HotChannel::control, c));
  for (int tries = 0; tries < 100 && wrong_type + controls < 2; ++tries) sub->dispatch(10'000'000);
  EXPECT_EQ(wrong_type.load(), 1);
  EXPECT_EQ(controls, 1);
}

TEST_F(ShmTransportTest, AMessageOfTheWrongTypeIsCountedNotHandedOn) {
  in_launch_namespaces([&] {
    const auto pub = make_loop_transport(TransportKind::shm, "pub");
    const auto sub = make_loop_transport(TransportKind::shm, "sub");
    expect_wrong_type_is_counted(pub.get(), sub.get());
  });
}

TEST(LcmTransport, AMessageOfTheWrongTypeIsCountedNotHandedOn) {
  setenv("HDDSERVO_LCM_URL", "memq://",
         1);  // in-process, one instance sends and receives: no network
  const auto bus = make_loop_transport(TransportKind::lcm, "both");
  expect_wrong_type_is_counted(bus.get(), bus.get());
}

TEST(LcmTransport, BytesArriveUnchangedInOrder) {
  setenv("HDDSERVO_LCM_URL", "memq://", 1);
  const auto bus =
      make_loop_transport(TransportKind::lcm, "both");  // memq: one instance sends and receives
  std::vector<std::vector<uint8_t>> got;
  bus->subscribe(HotChannel::position,
                 [&](const uint8_t* d, int n) { got.emplace_back(d, d + n); });
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(bus->publish(HotChannel::position, position(k)));
  EXPECT_EQ(bus->dispatch(10'000'000), 5);
  ASSERT_EQ(got.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(got[static_cast<size_t>(k)], encoded(position(k))) << k;
}

TEST(TransportKind, NamesMapBothWaysAndAnythingElseIsRefused) {
  EXPECT_EQ(parse_enum(transport_names(), "shm", "--transport"), TransportKind::shm);
  EXPECT_EQ(parse_enum(transport_names(), "lcm", "--transport"), TransportKind::lcm);
  EXPECT_STREQ(to_string(TransportKind::shm), "shm");
  EXPECT_STREQ(to_string(TransportKind::lcm), "lcm");
  EXPECT_THROW(parse_enum(transport_names(), "udp", "--transport"), ConfigError);
  EXPECT_STREQ(lcm_channel_name(HotChannel::truth), "HDD_TRUTH");
}

// The monitor's intake (transport/hot_channel_intake.hpp): 6,000 positions published at 20 kHz
// while nobody drains the intake for the whole 0.3 s (a monitor main thread stalled 47 times longer
// than the shared-memory queue of 256 holds): every one arrives, in order and unchanged, and the
// counts say so. Through a ring too small for them (8 kB: about 100 positions) the rest are counted
// as ring_full, exactly: records + ring_full == published, and what arrives is the records.
TEST_F(ShmTransportTest,
       TheMonitorIntakeKeepsEveryMessageThroughAStallOfItsReaderAndCountsWhatItCannot) {
  in_launch_namespaces([&] {
    for (const size_t ring_bytes : {size_t{1} << 20, size_t{8} << 10}) {
      const auto pub = make_loop_transport(TransportKind::shm, "pub");
      const auto hot = make_loop_transport(TransportKind::shm, "intake");
      HotChannelIntake intake(*hot, ring_bytes);
      pub->advertise(HotChannel::position);
      ASSERT_TRUE(pub->wait_for_subscribers(5.0));
      intake.start();
      constexpr int kPublished = 6000;
      PeriodicClock clock(50'000, monotonic_ns());
      for (int k = 0; k < kPublished; ++k) {
        ASSERT_TRUE(pub->publish(HotChannel::position, position(k)));
        (void)clock.wait_next();
      }
      intake.stop();
      std::vector<int64_t> seqs;
      bool intact = true;
      intake.drain([&](HotChannel ch, const uint8_t* d, int n, int64_t) {
        EXPECT_EQ(ch, HotChannel::position);
        hddservo::position_t m{};
        ASSERT_TRUE(decode_checked(m, d, n));
        intact = intact && std::vector<uint8_t>(d, d + n) == encoded(position(m.seq));
        seqs.push_back(m.seq);
      });
      const IntakeCounts c = intake.counts();
      EXPECT_TRUE(intact);
      EXPECT_EQ(c.queue_overflows, 0)
          << "the intake polls every 1 ms; 256 queued positions are 12.8 ms here";
      EXPECT_EQ(c.records + c.ring_full, kPublished) << "ring " << ring_bytes;
      EXPECT_EQ(static_cast<int64_t>(seqs.size()), c.records);
      EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
      if (ring_bytes == (size_t{1} << 20)) {
        EXPECT_EQ(c.records, kPublished);
        for (int k = 0; k < kPublished && k < static_cast<int>(seqs.size()); ++k)
          ASSERT_EQ(seqs[static_cast<size_t>(k)], k);
      } else {
        EXPECT_GT(c.ring_full, kPublished / 2);
        EXPECT_LE(c.peak_bytes, ring_bytes);
      }
    }
  });
}

// A queue overflow reaches the intake's reader where it happened in the stream (the bridge counts
// the seqs lost across it from the next message): polls 1 and 3 of a scripted transport deliver
// positions 0, 1 and 5, 6; poll 3 reports, before 5, that the position queue overflowed. drain()
// then hands on 0, 1, the overflow, 5, 6, in that order; a reader without on_overflow sees only the
// messages.
class ScriptedTransport final : public LoopTransport {
 public:
  TransportKind kind() const noexcept override { return TransportKind::shm; }
  using LoopTransport::subscribe;
  void subscribe(HotChannel channel, RawHandler handler, Wake) override {
    if (channel == HotChannel::position) handler_ = std::move(handler);
  }
  void advertise(HotChannel) override {}
  bool wait_for_subscribers(double) override { return true; }
  bool wait_for_subscriptions(double) override { return true; }
  bool publish_bytes(HotChannel, const uint8_t*, int) noexcept override { return false; }
  int dispatch(int64_t) noexcept override {
    const int poll = ++polls_;
    const std::vector<int64_t> seqs = poll == 1   ? std::vector<int64_t>{0, 1}
                                      : poll == 3 ? std::vector<int64_t>{5, 6}
                                                  : std::vector<int64_t>{};
    for (int64_t k : seqs) {
      if (k == 5 && on_loss_) on_loss_();  // 2, 3 and 4 were lost before 5
      const std::vector<uint8_t> b = encoded(position(k));
      handler_(b.data(), static_cast<int>(b.size()));
    }
    return static_cast<int>(seqs.size());
  }
  void report_losses(HotChannel channel, std::function<void()> on_loss) override {
    if (channel == HotChannel::position) on_loss_ = std::move(on_loss);
  }
  std::atomic<int> polls_{0};

 private:
  RawHandler handler_;
  std::function<void()> on_loss_;
};

TEST(HotChannelIntake, AQueueOverflowIsHandedOnWhereItHappenedInTheStream) {
  ScriptedTransport hot;
  HotChannelIntake intake(hot, size_t{1} << 16);
  intake.start();
  while (hot.polls_.load() < 4) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  intake.stop();
  std::vector<std::string> seen;
  const int messages = intake.drain(
      [&](HotChannel, const uint8_t* d, int n, int64_t) {
        hddservo::position_t m{};
        ASSERT_TRUE(decode_checked(m, d, n));
        seen.push_back(std::to_string(m.seq));
      },
      [&](HotChannel ch) { seen.push_back(std::string("overflow ") + lcm_channel_name(ch)); });
  EXPECT_EQ(messages, 4);
  EXPECT_EQ(seen, (std::vector<std::string>{"0", "1", "overflow HDD_POSITION", "5", "6"}));
  EXPECT_EQ(intake.counts().queue_overflows, 1);
  EXPECT_EQ(intake.counts().records, 4);
}

// The bridge's intake copies only what the live view publishes: with a filter keeping the even
// seqs, the scripted stream 0, 1, overflow, 5, 6 reaches drain as 0 (copied), 1 (seq only), the
// overflow, 5 (seq only), 6 (copied), in that order, and BridgeCounts fed from it counts all four
// taken and the 3 positions lost across the overflow (5 - 1 - 1), as from the full copies.
TEST(HotChannelIntake, AFilteredIntakeCopiesWhatItKeepsAndHandsOnTheSeqOfTheRestInStreamOrder) {
  ScriptedTransport hot;
  HotChannelIntake intake(hot, size_t{1} << 16);
  intake.copy_only_if([](HotChannel, const uint8_t* d, int n) { return wire_seq(d, n) % 2 == 0; });
  intake.start();
  while (hot.polls_.load() < 4) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  intake.stop();
  std::vector<std::string> seen;
  BridgeCounts counts;
  const int messages = intake.drain(
      [&](HotChannel ch, const uint8_t* d, int n, int64_t) {
        hddservo::position_t m{};
        ASSERT_TRUE(decode_checked(m, d, n));
        seen.push_back("copied " + std::to_string(m.seq));
        counts.taken(ch, m.seq);
      },
      [&](HotChannel ch) {
        seen.push_back("overflow");
        counts.overflowed(ch);
      },
      [&](HotChannel ch, int64_t seq) {
        seen.push_back("seq " + std::to_string(seq));
        counts.taken(ch, seq);
      });
  EXPECT_EQ(messages, 4);
  EXPECT_EQ(seen, (std::vector<std::string>{"copied 0", "seq 1", "overflow", "seq 5", "copied 6"}));
  EXPECT_EQ(counts.channel(HotChannel::position).taken, 4);
  EXPECT_EQ(counts.channel(HotChannel::position).lost, 3);
  EXPECT_EQ(counts.channel(HotChannel::position).last_seq, 6);
  EXPECT_EQ(intake.counts().records, 4);
  EXPECT_THROW(intake.copy_only_if(nullptr), std::logic_error) << "only before start()";
}

// CpuWindow: the CPU and wall time between the first and the last mark, hand-worked: marks at
// (cpu 1.0 s, wall 5.0 s), (1.2, 5.5), (1.5, 7.0) give 0.5 s of CPU over 2.0 s, a quarter of a
// core.
TEST(CpuWindow, MeasuresFromTheFirstMarkToTheLast) {
  CpuWindow w;
  EXPECT_FALSE(w.seen());
  EXPECT_EQ(w.share(), 0.0);
  w.mark(1'000'000'000, 5'000'000'000);
  EXPECT_EQ(w.share(), 0.0) << "one mark is a window of no length";
  w.mark(1'200'000'000, 5'500'000'000);
  w.mark(1'500'000'000, 7'000'000'000);
  EXPECT_NEAR(w.cpu_s(), 0.5, 1e-12);
  EXPECT_NEAR(w.wall_s(), 2.0, 1e-12);
  EXPECT_NEAR(w.share(), 0.25, 1e-12);
  const nlohmann::json j = nlohmann::json::parse(w.to_json_text());
  EXPECT_NEAR(j["cpu_s"].get<double>(), 0.5, 1e-6);
  EXPECT_NEAR(j["wall_s"].get<double>(), 2.0, 1e-6);
}

}  // namespace
}  // namespace hddservo::transport
