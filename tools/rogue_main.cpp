// hddservo_rogue: the rogue publisher of `servo stress --fault rogue:control:count=N` (README, "Fault
// injection"). Started by the launcher with the launch's other processes, before the plant (over shm it
// joins that launch's RouDi through HDDSERVO_SHM_NAMESPACE_PID, which the launcher sets; over LCM it
// publishes in the launch's network namespace), it announces "ready", watches HDD_POSITION and, from the
// first position with seq >= --from-sample, puts N messages on HDD_CONTROL (or HDD_POSITION), one every
// --interval-us, of the --kind asked for:
//   mixed (HDD_CONTROL), cycling three kinds:
//     i mod 3 = 0  a well-formed control_t from a foreign sender id (99): the plant counts wrong_sender
//     i mod 3 = 1  a control_t with the controller's sender id and n_u = 0: the plant counts bad_size
//     i mod 3 = 2  40 bytes of garbage (common/rng.hpp): no control_t, the plant counts wrong_type
//   negative-count (HDD_CONTROL): the 86 bytes of a control_t's fixed part declaring n_ahead_values = -1
//     (LCM's decoder resized u_ahead to 2^64 - 1 and threw): the plant counts wrong_type, the monitor unknown
//   future-no-ahead (HDD_CONTROL): a well-formed control_t from the controller's sender id with no
//     predictions and seq 10^9 past the newest position: the plant counts future (once bad_size: decoded
//     into the message of an honest control, it kept that control's predictions), the monitor out_of_run
//   nan-position (HDD_POSITION): a position_t from the plant's sender id for the sample after the newest
//     one, position NaN: the controller counts position_not_finite, the monitor non_finite_positions
// Every control of mixed and negative-count has seq = samples + i, past the run, so that the monitor counts
// it out_of_run (or unknown) and none of them lands in the run's trace. At the end it reports what it sent
// as a "fault_counts" event.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <limits>
#include <vector>
#include <nlohmann/json.hpp>
#include <thread>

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
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hddservo rogue publisher: wrong-sender, bad-size and garbage messages on HDD_CONTROL"};
  std::string scenario_path;
  int64_t count = 0, interval_us = 1000;
  app.add_option("scenario", scenario_path, "scenario YAML of the running launch")->required();
  app.add_option("--count", count, "messages to send")->required()->check(CLI::PositiveNumber);
  std::string kind = "mixed";
  app.add_option("--kind", kind, "what to send (README, \"Fault injection\")")
      ->check(CLI::IsMember({"mixed", "negative-count", "future-no-ahead", "nan-position"}));
  app.add_option("--interval-us", interval_us, "time between two messages [us]")->check(CLI::Range(1, 1000000));
  int64_t from_sample = 0;
  app.add_option("--from-sample", from_sample, "start once the plant has published this sample")->check(CLI::NonNegativeNumber);
  HotChannelOptions hot_options;
  hot_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("rogue", hot_options.log_level);
  return run_process("rogue", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, hot_options.overrides());
    transport::prepare_process_transport(hot_transport_kind(spec), "rogue");
    LcmBus aux("rogue", LcmBus::Use::send_only);
    const auto bus = transport::make_loop_transport(hot_transport_kind(spec), "rogue");
    const transport::HotChannel target =
        kind == "nan-position" ? transport::HotChannel::position : transport::HotChannel::control;
    bus->advertise(target);
    int64_t newest_position = -1;  // the seq of the newest position seen (its int64 after the fingerprint)
    bus->subscribe(transport::HotChannel::position, [&](const uint8_t* data, int size) {
      newest_position = std::max(newest_position, transport::wire_seq(data, size));
    });
    if (!bus->wait_for_subscribers(5.0))
      throw TransportError(std::string("rogue: no subscriber on ") + transport::lcm_channel_name(target) + " within 5 s");
    if (!bus->wait_for_subscriptions(5.0)) throw TransportError("rogue: HDD_POSITION not connected within 5 s");
    publish_event(aux, 99, "rogue", "ready", "from sample " + std::to_string(from_sample) + ", " + std::to_string(count) + " messages");
    while (newest_position < from_sample && !g_stop_requested) bus->dispatch(10'000'000);
    const int64_t started_at = newest_position;
    hddservo::control_t msg{};
    transport::reserve_arrays(msg);
    Rng rng(spec.seed);
    std::array<uint8_t, kGarbageBytes> garbage{};
    int64_t wrong_sender = 0, bad_size = 0, garbage_sent = 0, failed = 0, sent = 0;
    if (kind != "mixed") {
      // The hostile kinds: one message each time, from the same fixed bytes or message.
      hddservo::control_t negative{};
      negative.sender_id = kController;
      negative.n_u = 1;
      std::vector<uint8_t> bytes(static_cast<size_t>(negative.getEncodedSize()));
      hddservo::position_t nan_position{};
      nan_position.sender_id = kPlant;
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
                    nlohmann::json{{"injector", "rogue"}, {"channel", kind == "nan-position" ? "position" : "control"}, {"kind", kind},
                                   {"sent", sent}, {"failed", failed}, {"from_sample", from_sample},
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
                  nlohmann::json{{"injector", "rogue"}, {"channel", "control"}, {"wrong_sender", wrong_sender},
                                 {"bad_size", bad_size}, {"garbage", garbage_sent}, {"failed", failed},
                                 {"sent", wrong_sender + bad_size + garbage_sent}, {"from_sample", from_sample},
                                 {"started_at_sample", started_at}}
                      .dump());
    return 0;
  });
}
