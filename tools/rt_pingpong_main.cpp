// hddservo_rt_pingpong: the bare two-process loop that `servo bench rt` holds the trio against. A
// "plant" thread wakes every period T (SCHED_FIFO, its own CPU; or spinning there, --plant-clock
// spin), takes whatever answers have come, and publishes sample k; a "peer" process answers each
// sample at once. No model, no law: what is left is the clock, the middleware and the wake-up, so
// the trio's own cost is the difference. Counted as the plant node counts: a miss is a tick k >= 1
// by which the answer to k-1 has not come; an overrun a skipped period. Prints one JSON line, after
// "RESULT ".
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "common/histogram.hpp"
#include "common/rt_loop.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/position_t.hpp"
#include "transport/loop_transport.hpp"
#include "transport/message_arrays.hpp"
#include "transport/roudi_launch.hpp"
#include "transport/shm_transport.hpp"

using namespace hddservo;
using transport::HotChannel;

namespace {

volatile std::sig_atomic_t g_stop = 0;

// The peer: answers every sample with a control carrying its seq, until SIGTERM.
int run_peer(transport::TransportKind kind, int cpu, int priority, transport::WaitPolicy wait) {
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  transport::prepare_process_transport(kind, "pingpong_peer");
  enter_realtime({.priority = priority, .cpu = cpu});
  const auto bus = transport::make_loop_transport(kind, "pingpong_peer", wait);
  hddservo::position_t y{};
  hddservo::control_t u{};
  transport::reserve_arrays(u);
  u.n_u = 1;
  int64_t pending = -1;
  bus->subscribe(HotChannel::position, [&](const uint8_t* d, int n) {
    if (transport::decode_checked(y, d, n)) pending = y.seq;
  });
  bus->advertise(HotChannel::control);
  while (!g_stop) {
    if (bus->dispatch(50'000'000) <= 0 || pending < 0) continue;
    u.seq = pending;
    u.t_mono_ns = monotonic_ns();
    bus->publish(HotChannel::control, u);
    pending = -1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bare two-process loop: clock, middleware and wake-up, nothing else"};
  std::string transport_name = "shm";
  double rate_hz = 26400.0, seconds = 5.0, spin_us = 0.0;
  int plant_cpu = 1, peer_cpu = 0, plant_priority = 80, peer_priority = 79;
  app.add_option("--transport", transport_name)->check(CLI::IsMember(transport_names().names()));
  app.add_option("--rate", rate_hz, "plant clock [Hz]")->check(CLI::Range(10.0, 100000.0));
  app.add_option("--seconds", seconds, "run length [s]")->check(CLI::Range(0.1, 600.0));
  app.add_option("--plant-cpu", plant_cpu);
  app.add_option("--peer-cpu", peer_cpu);
  app.add_option("--plant-priority", plant_priority)->check(CLI::Range(1, 98));
  app.add_option("--peer-priority", peer_priority)->check(CLI::Range(1, 98));
  std::string plant_clock = "sleep";
  app.add_option("--plant-clock", plant_clock,
                 "sleep: SCHED_FIFO and clock_nanosleep; spin: poll the clock at SCHED_OTHER, nice "
                 "-20 (realtime.plant_clock)")
      ->check(CLI::IsMember(plant_clock_names().names()));
  app.add_option("--spin-us", spin_us, "both loops poll this long before blocking [us]")
      ->check(CLI::Range(0.0, 1000.0));
  CLI11_PARSE(app, argc, argv);
  const transport::TransportKind kind =
      parse_enum(transport_names(), transport_name, "--transport");
  const transport::WaitPolicy wait{.spin_ns = static_cast<int64_t>(spin_us * 1e3)};

  // Shared memory: a RouDi of our own, in namespaces of our own (as `servo launch` does).
  pid_t roudi = -1;
  std::filesystem::path dir;
  if (kind == transport::TransportKind::shm) {
    dir =
        std::filesystem::temp_directory_path() / ("hddservo_pingpong_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    roudi = start_roudi(dir.string()).pid;
    if (!wait_roudi_ready({roudi}, 10.0,
                          [&] { return waitpid(roudi, nullptr, WNOHANG) == roudi; })) {
      std::cerr << "rt_pingpong: RouDi did not start (" << (dir / "roudi.log").string() << ")\n";
      return 2;
    }
    setenv(transport::kShmNamespaceEnv, std::to_string(roudi).c_str(), 1);
  }
  const pid_t peer = fork();
  if (peer == 0) _exit(run_peer(kind, peer_cpu, peer_priority, wait));

  transport::prepare_process_transport(kind, "pingpong_plant");
  const bool spin =
      parse_enum(plant_clock_names(), plant_clock, "--plant-clock") == PlantClock::spin;
  const RtStatus rt =
      enter_realtime({.priority = plant_priority, .cpu = plant_cpu, .spinner = spin});
  const auto bus = transport::make_loop_transport(kind, "pingpong_plant", wait);
  hddservo::position_t y{};
  hddservo::control_t u{};
  transport::reserve_arrays(u);
  int64_t last_answer = -1;
  bus->subscribe(HotChannel::control, [&](const uint8_t* d, int n) {
    if (transport::decode_checked(u, d, n)) last_answer = std::max(last_answer, u.seq);
  });
  bus->advertise(HotChannel::position);
  const bool connected = bus->wait_for_subscribers(10.0) && bus->wait_for_subscriptions(10.0);
  const int64_t period_ns = static_cast<int64_t>(std::llround(1e9 / rate_hz));
  const int64_t samples = static_cast<int64_t>(std::llround(seconds * rate_hz));
  LatencyHistogram wake(1000), exec(1000);
  int64_t ticks = 0, misses = 0;
  PeriodicClock clock(period_ns, monotonic_ns() + 200'000'000, 0,
                      spin ? PeriodicClock::Wait::spin : PeriodicClock::Wait::sleep);
  int64_t k = 0;
  while (connected && k < samples) {
    const PeriodicClock::Tick tick = clock.wait_next();
    k = tick.index;
    if (k >= samples) break;
    bus->dispatch(0);
    if (k >= 1 && last_answer < k - 1) ++misses;
    y.seq = k;
    y.t_mono_ns = monotonic_ns();
    y.t_sample_ns = tick.intended_ns;
    bus->publish(HotChannel::position, y);
    ++ticks;
    wake.record(tick.late_ns, k);
    exec.record(monotonic_ns() - tick.woke_ns, k);
  }
  kill(peer, SIGTERM);
  waitpid(peer, nullptr, 0);
  if (!connected) std::cerr << "rt_pingpong: the peer did not connect within 10 s\n";
  if (connected)
    std::printf(
        "RESULT {\"transport\": \"%s\", \"rate_hz\": %.1f, \"rt\": %s, \"samples\": %lld, "
        "\"ticks\": %lld, \"misses\": %lld, "
        "\"miss_ratio\": %.6f, \"overruns\": %lld, \"overrun_ratio\": %.6f, \"wake_p50_us\": %.1f, "
        "\"wake_p99_us\": %.1f, "
        "\"exec_p50_us\": %.1f, \"exec_p99_us\": %.1f, \"spin_us\": %.1f, \"plant_cpu\": %d, "
        "\"peer_cpu\": %d, "
        "\"plant_clock\": \"%s\"}\n",
        transport_name.c_str(), rate_hz, rt.realtime() ? "true" : "false",
        static_cast<long long>(samples), static_cast<long long>(ticks),
        static_cast<long long>(misses),
        static_cast<double>(misses) / static_cast<double>(std::max<int64_t>(ticks, 1)),
        static_cast<long long>(clock.overruns()),
        static_cast<double>(clock.overruns()) / static_cast<double>(std::max<int64_t>(samples, 1)),
        wake.quantile_ns(0.5) / 1e3, wake.quantile_ns(0.99) / 1e3, exec.quantile_ns(0.5) / 1e3,
        exec.quantile_ns(0.99) / 1e3, spin_us, plant_cpu, peer_cpu, plant_clock.c_str());
  std::fflush(stdout);
  // RouDi ends by sending SIGTERM to every application still registered, this one included.
  std::signal(SIGTERM, SIG_IGN);
  if (roudi > 0) {
    kill(roudi, SIGTERM);
    waitpid(roudi, nullptr, 0);
    std::filesystem::remove_all(dir);
  }
  std::_Exit(connected ? 0 : 2);  // skip iceoryx's static clean-up: its RouDi is gone
}
