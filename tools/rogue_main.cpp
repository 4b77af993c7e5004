// hddservo_rogue: the rogue publisher of `servo stress --fault rogue:...` (README, "Fault
// injection"). Started by the launcher with the launch's other processes, before the plant (over
// shm it joins that launch's RouDi through HDDSERVO_SHM_NAMESPACE_PID, which the launcher sets;
// over LCM it publishes in the launch's network namespace), it announces "ready", watches
// HDD_POSITION and, from the first position with seq >= --from-sample, puts N messages on
// HDD_CONTROL or HDD_POSITION, one every --interval-us, of the
// --kind asked for. Two are outsiders, started without the launch key (common/launch_key.hpp), so
// every well-formed message they send carries key 0 and is refused as bad_key:
//   mixed (HDD_CONTROL), cycling three kinds:
//     i mod 3 = 0  a well-formed control_t from a foreign sender id (99): the plant counts
//     wrong_sender i mod 3 = 1  a control_t with the controller's sender id and n_u = 0: the plant
//     counts bad_size i mod 3 = 2  40 bytes of garbage (common/rng.hpp): no control_t, the plant
//     counts wrong_type
//   spoof-position (HDD_POSITION): on each new real position y_p, a well-formed position_t with the
//     plant's sender id, seq p + 1 and y_p + 50 tracks, racing the real one: the controller counts
//     position_bad_key, the refgen and the monitor bad_key
// The other three stand for a faulty process inside the launch: the launcher gives them its key, so
// what they send is judged on its content:
//   negative-count (HDD_CONTROL): the fixed part of a control_t declaring n_ahead_values = -1
//   (LCM's
//     decoder, given it, resizes u_ahead to 2^64 - 1 and throws): the plant counts wrong_type, the
//     monitor unknown
//   future-no-ahead (HDD_CONTROL): a well-formed control_t from the controller's sender id with no
//     predictions and seq 10^9 past the newest position: the plant counts future (not bad_size:
//     decoded into the message of an honest control, it would keep that control's predictions), the
//     monitor out_of_run
//   nan-position (HDD_POSITION): a position_t from the plant's sender id for the sample after the
//   newest
//     one, position NaN: the controller counts position_not_finite, the monitor
//     non_finite_positions
// Every control of mixed and negative-count has seq = samples + i, past the run, so that none of
// them lands in the run's trace. At the end it reports what it sent as a "fault_counts" event.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "common/launch_key.hpp"
#include "common/rng.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/position_t.hpp"
#include "processes/hot_channels.hpp"
#include "transport/fault_spec.hpp"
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
  CLI::App app{
      "hddservo rogue publisher: wrong-sender, bad-size and garbage messages on HDD_CONTROL"};
  int64_t count = 0, interval_us = 1000;
  app.add_option("--count", count, "messages to send")->required()->check(CLI::PositiveNumber);
  std::string kind = "mixed";
  app.add_option("--kind", kind, "what to send (README, \"Fault injection\")")
      ->check(CLI::IsMember(
          {"mixed", "negative-count", "future-no-ahead", "nan-position", "spoof-position"}));
  app.add_option("--interval-us", interval_us, "time between two messages [us]")
      ->check(CLI::Range(1, 1000000));
  int64_t from_sample = 0;
  app.add_option("--from-sample", from_sample, "start once the plant has published this sample")
      ->check(CLI::NonNegativeNumber);
  ProcessOptions process_options;  // the launch's resolved scenario and --log-level
  process_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("rogue", process_options.log_level);
  return run_process("rogue", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(process_options.scenario_path);
    transport::prepare_process_transport(hot_transport_kind(spec), "rogue");
    LcmBus aux("rogue", LcmBus::Use::send_only);
    const auto bus = transport::make_loop_transport(hot_transport_kind(spec), "rogue");
    const bool on_position = kind == "nan-position" || kind == "spoof-position";
    const transport::HotChannel target =
        on_position ? transport::HotChannel::position : transport::HotChannel::control;
    bus->advertise(target);
    // 0 for an outsider (mixed, spoof-position: the launcher withholds the key), the launch's
    // otherwise.
    const auto key = static_cast<int64_t>(launch_key_from_environment());
    int64_t newest_position = -1;  // the seq of the newest real position seen
    hddservo::position_t seen{}, fake{};
    bool seen_new = false;
    bus->subscribe(transport::HotChannel::position, [&](const uint8_t* data, int size) {
      const int64_t seq = transport::wire_seq(data, size);
      if (seq <= newest_position) return;  // older, or one of its own
      hddservo::position_t m{};
      if (!transport::decode_checked(m, data, size) || m.sender_id != kPlant) return;
      if (m.seq == fake.seq && m.position == fake.position)
        return;                                // its own spoof (LCM loops it back)
      if (!std::isfinite(m.position)) return;  // its own NaN position
      newest_position = seq;
      seen = m;
      seen_new = true;
    });
    if (!bus->wait_for_subscribers(5.0))
      throw TransportError(std::string("rogue: no subscriber on ") +
                           transport::lcm_channel_name(target) + " within 5 s");
    if (!bus->wait_for_subscriptions(5.0))
      throw TransportError("rogue: HDD_POSITION not connected within 5 s");
    publish_event(
        aux, 99, "rogue", "ready",
        "from sample " + std::to_string(from_sample) + ", " + std::to_string(count) + " messages");
    while (newest_position < from_sample && !g_stop_requested) bus->dispatch(10'000'000);
    const int64_t started_at = newest_position;
    if (kind == "spoof-position") {
      // One spoof per new real position: the plant's sender, the next seq, 50 tracks off, key 0.
      int64_t spoofed = 0, failed = 0;
      seen_new = false;
      while (spoofed + failed < count && !g_stop_requested) {
        bus->dispatch(1'000'000);
        if (!seen_new) continue;
        seen_new = false;
        fake = seen;
        fake.seq = seen.seq + 1;
        fake.t_mono_ns = monotonic_ns();
        fake.t_sample_ns =
            seen.t_sample_ns +
            (seen.t_sample_ns > 0 ? static_cast<int64_t>(spec.sample_time_s * 1e9) : 0);
        fake.position = seen.position + kSpoofOffset;
        fake.launch_key = key;
        const bool ok = bus->publish(transport::HotChannel::position, fake);
        spoofed += ok;
        failed += !ok;
        std::this_thread::sleep_for(std::chrono::microseconds(interval_us));
      }
      publish_event(aux, 99, "rogue", "fault_counts",
                    nlohmann::json{{"injector", "rogue"},
                                   {"channel", "position"},
                                   {"kind", kind},
                                   {"spoofed_positions", spoofed},
                                   {"offset", kSpoofOffset},
                                   {"failed", failed},
                                   {"sent", spoofed},
                                   {"from_sample", from_sample},
                                   {"started_at_sample", started_at}}
                        .dump());
      return 0;
    }
    hddservo::control_t msg{};
    msg.launch_key = key;
    transport::reserve_arrays(msg);
    Rng rng(spec.seed);
    std::array<uint8_t, kGarbageBytes> garbage{};
    int64_t wrong_sender = 0, bad_size = 0, garbage_sent = 0, failed = 0, sent = 0;
    if (kind != "mixed") {
      // The hostile kinds: one message each time, from the same fixed bytes or message.
      hddservo::control_t negative{};
      negative.sender_id = kController;
      negative.launch_key = key;
      negative.n_u = 1;
      std::vector<uint8_t> bytes(static_cast<size_t>(negative.getEncodedSize()));
      hddservo::position_t nan_position{};
      nan_position.sender_id = kPlant;
      nan_position.launch_key = key;
      nan_position.position = std::numeric_limits<double>::quiet_NaN();
      for (int64_t i = 0; i < count && !g_stop_requested; ++i) {
        bus->dispatch(0);  // the newest position, for the seqs that follow it
        bool ok = false;
        if (kind == "negative-count") {
          negative.seq = spec.samples() + i;
          negative.t_mono_ns = monotonic_ns();
          negative.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
          const int at = transport::control_fixed_bytes() - 2;  // n_ahead_values, big-endian int16
          bytes[static_cast<size_t>(at)] = bytes[static_cast<size_t>(at) + 1] = 0xff;
          ok = bus->publish_bytes(target, bytes.data(), static_cast<int>(bytes.size()));
        } else if (kind == "future-no-ahead") {
          msg.seq = newest_position + transport::kFutureSeqOffset;
          msg.sender_id = kController;
          msg.t_mono_ns = monotonic_ns();
          msg.n_u = 1;
          msg.u[0] = 0.0;
          msg.n_ahead = 0;
          msg.n_ahead_values = 0;
          msg.u_ahead.clear();
          ok = bus->publish(target, msg);
        } else {
          nan_position.seq = newest_position + 1;
          nan_position.t_mono_ns = monotonic_ns();
          ok = bus->publish(target, nan_position);
        }
        sent += ok;
        failed += !ok;
        std::this_thread::sleep_for(std::chrono::microseconds(interval_us));
      }
      publish_event(aux, 99, "rogue", "fault_counts",
                    nlohmann::json{{"injector", "rogue"},
                                   {"channel", kind == "nan-position" ? "position" : "control"},
                                   {"kind", kind},
                                   {"sent", sent},
                                   {"failed", failed},
                                   {"from_sample", from_sample},
                                   {"started_at_sample", started_at}}
                        .dump());
      return 0;
    }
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
                  nlohmann::json{{"injector", "rogue"},
                                 {"channel", "control"},
                                 {"wrong_sender", wrong_sender},
                                 {"bad_size", bad_size},
                                 {"garbage", garbage_sent},
                                 {"failed", failed},
                                 {"sent", wrong_sender + bad_size + garbage_sent},
                                 {"from_sample", from_sample},
                                 {"started_at_sample", started_at}}
                      .dump());
    return 0;
  });
}
