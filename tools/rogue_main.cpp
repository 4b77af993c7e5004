// hddservo_rogue: the rogue publisher of `servo stress --fault rogue:control:count=N` (README, "Fault
// injection"). Started by the launcher with the launch's other processes, before the plant (over shm it
// joins that launch's RouDi through HDDSERVO_SHM_NAMESPACE_PID, which the launcher sets; over LCM it
// publishes in the launch's network namespace), it announces "ready", watches HDD_POSITION and, from the
// first position with seq >= --from-sample, puts N messages on HDD_CONTROL, one every --interval-us,
// cycling three kinds:
//   i mod 3 = 0  a well-formed control_t from a foreign sender id (99): the plant counts wrong_sender
//   i mod 3 = 1  a control_t with the controller's sender id and n_u = 0: the plant counts bad_size
//   i mod 3 = 2  40 bytes of garbage (common/rng.hpp): no control_t, the plant counts wrong_type
// Every control it sends has seq = samples + i, past the run, so that none of them lands in the run's trace.
// With --channel position (`--fault rogue:position:count=N`) it spoofs the plant instead: on each new
// position y_p it sees it puts a well-formed position_t on HDD_POSITION with the plant's sender id, seq
// p + 1 and y_p + 50 tracks, racing the real one. It is started outside the launch's key (the launcher
// withholds HDDSERVO_LAUNCH_KEY from it, common/launch_key.hpp), so every node refuses what it sends as
// bad_key. At the end it reports what it sent as a "fault_counts" event.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/launch_key.hpp"
#include "common/rng.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/position_t.hpp"
#include "processes/hot_channels.hpp"
#include "transport/loop_transport.hpp"
#include "transport/message_arrays.hpp"
#include "transport/process.hpp"

using namespace hddservo;

namespace {
constexpr int32_t kRogueSender = 99;
constexpr int kGarbageBytes = 40;
constexpr double kSpoofOffset = 50.0;  // [output unit]: the spoofed positions' jump
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hddservo rogue publisher: wrong-sender, bad-size and garbage messages on HDD_CONTROL"};
  std::string scenario_path;
  int64_t count = 0, interval_us = 1000;
  app.add_option("scenario", scenario_path, "scenario YAML of the running launch")->required()->check(CLI::ExistingFile);
  app.add_option("--count", count, "messages to send")->required()->check(CLI::PositiveNumber);
  app.add_option("--interval-us", interval_us, "time between two messages [us]")->check(CLI::Range(1, 1000000));
  int64_t from_sample = 0;
  app.add_option("--from-sample", from_sample, "start once the plant has published this sample")->check(CLI::NonNegativeNumber);
  std::string channel = "control";
  app.add_option("--channel", channel, "control: bad controls to the plant; position: spoofed positions")
      ->check(CLI::IsMember({"control", "position"}));
  HotChannelOptions hot_options;
  hot_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("rogue", hot_options.log_level);
  return run_process("rogue", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, hot_options.overrides());
    transport::prepare_process_transport(hot_transport_kind(spec), "rogue");
    LcmBus aux("rogue", LcmBus::Use::send_only);
    const auto bus = transport::make_loop_transport(hot_transport_kind(spec), "rogue");
    const bool spoof = channel == "position";
    bus->advertise(spoof ? transport::HotChannel::position : transport::HotChannel::control);
    int64_t newest_position = -1;  // the seq of the newest position seen (its int64 after the fingerprint)
    hddservo::position_t seen{}, fake{};
    bool seen_new = false;
    bus->subscribe(transport::HotChannel::position, [&](const uint8_t* data, int size) {
      const int64_t seq = transport::wire_seq(data, size);
      if (seq <= newest_position) return;  // older, or one of its own
      hddservo::position_t m{};
      if (m.decode(data, 0, size) < 0 || m.sender_id != kPlant) return;
      if (m.seq == fake.seq && m.position == fake.position) return;  // its own spoof (LCM loops it back)
      newest_position = seq;
      seen = m;
      seen_new = true;
    });
    if (!bus->wait_for_subscribers(5.0)) throw TransportError("rogue: no subscriber on its channel within 5 s");
    if (!bus->wait_for_subscriptions(5.0)) throw TransportError("rogue: HDD_POSITION not connected within 5 s");
    publish_event(aux, 99, "rogue", "ready", "from sample " + std::to_string(from_sample) + ", " + std::to_string(count) + " messages");
    while (newest_position < from_sample && !g_stop_requested) bus->dispatch(10'000'000);
    const int64_t started_at = newest_position;
    if (spoof) {
      // One spoof per new real position: the plant's sender, the next seq, 50 tracks off, whatever key it has.
      int64_t spoofed = 0, failed = 0;
      seen_new = false;
      while (spoofed + failed < count && !g_stop_requested) {
        bus->dispatch(1'000'000);
        if (!seen_new) continue;
        seen_new = false;
        fake = seen;
        fake.seq = seen.seq + 1;
        fake.t_mono_ns = monotonic_ns();
        fake.t_sample_ns = seen.t_sample_ns + (seen.t_sample_ns > 0 ? static_cast<int64_t>(spec.sample_time_s * 1e9) : 0);
        fake.position = seen.position + kSpoofOffset;
        fake.launch_key = static_cast<int64_t>(launch_key_from_environment());  // 0: it was not given the key
        const bool ok = bus->publish(transport::HotChannel::position, fake);
        spoofed += ok;
        failed += !ok;
        std::this_thread::sleep_for(std::chrono::microseconds(interval_us));
      }
      publish_event(aux, 99, "rogue", "fault_counts",
                    nlohmann::json{{"injector", "rogue"}, {"channel", "position"}, {"spoofed_positions", spoofed},
                                   {"offset", kSpoofOffset}, {"failed", failed}, {"sent", spoofed},
                                   {"from_sample", from_sample}, {"started_at_sample", started_at}}
                        .dump());
      return 0;
    }
    hddservo::control_t msg{};
    transport::reserve_arrays(msg);
    Rng rng(spec.seed);
    std::array<uint8_t, kGarbageBytes> garbage{};
    int64_t wrong_sender = 0, bad_size = 0, garbage_sent = 0, failed = 0;
    for (int64_t i = 0; i < count && !g_stop_requested; ++i) {
      msg.seq = spec.samples() + i;
      msg.t_mono_ns = monotonic_ns();
      msg.n_u = 1;
      msg.u[0] = 0.0;
      bool ok = false;
      switch (i % 3) {
        case 0:
          msg.sender_id = kRogueSender;
          ok = bus->publish(transport::HotChannel::control, msg);
          wrong_sender += ok;
          break;
        case 1:
          msg.sender_id = kController;
          msg.n_u = 0;
          ok = bus->publish(transport::HotChannel::control, msg);
          bad_size += ok;
          break;
        default:
          for (auto& b : garbage) b = static_cast<uint8_t>(rng.next_u64());
          ok = bus->publish_bytes(transport::HotChannel::control, garbage.data(), kGarbageBytes);
          garbage_sent += ok;
      }
      failed += !ok;
      std::this_thread::sleep_for(std::chrono::microseconds(interval_us));
    }
    publish_event(aux, 99, "rogue", "fault_counts",
                  nlohmann::json{{"injector", "rogue"}, {"channel", "control"}, {"wrong_sender", wrong_sender},
                                 {"bad_size", bad_size}, {"garbage", garbage_sent}, {"failed", failed},
                                 {"sent", wrong_sender + bad_size + garbage_sent}, {"from_sample", from_sample},
                                 {"started_at_sample", started_at}}
                      .dump());
    return 0;
  });
}
