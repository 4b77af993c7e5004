// hddservo_rogue: the rogue publisher of `servo stress --fault rogue:control:count=N` (README, "Fault
// injection"). Started by the launcher with the launch's other processes, before the plant (over shm it
// joins that launch's RouDi through HDDSERVO_SHM_NAMESPACE_PID, which the launcher sets; over LCM it
// publishes in the launch's network namespace), it announces "ready", watches HDD_POSITION and, from the
// first position with seq >= --from-sample, puts N messages on HDD_CONTROL, one every --interval-us,
// cycling three kinds:
//   i mod 3 = 0  a well-formed control_t from a foreign sender id (99): the plant counts wrong_sender
//   i mod 3 = 1  a control_t with the controller's sender id and n_u = 0: the plant counts bad_size
//   i mod 3 = 2  40 bytes of garbage (common/rng.hpp): no control_t, the plant counts wrong_type
// Every control it sends has seq = samples + i, past the run, so that the monitor counts it out_of_run
// and none of them lands in the run's trace. At the end it reports what it sent as a "fault_counts" event.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/rng.hpp"
#include "hddservo/control_t.hpp"
#include "processes/hot_channels.hpp"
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
    bus->advertise(transport::HotChannel::control);
    int64_t newest_position = -1;  // the seq of the newest position seen (its int64 after the fingerprint)
    bus->subscribe(transport::HotChannel::position, [&](const uint8_t* data, int size) {
      newest_position = std::max(newest_position, transport::wire_seq(data, size));
    });
    if (!bus->wait_for_subscribers(5.0)) throw TransportError("rogue: no subscriber on HDD_CONTROL within 5 s");
    if (!bus->wait_for_subscriptions(5.0)) throw TransportError("rogue: HDD_POSITION not connected within 5 s");
    publish_event(aux, 99, "rogue", "ready", "from sample " + std::to_string(from_sample) + ", " + std::to_string(count) + " messages");
    while (newest_position < from_sample && !g_stop_requested) bus->dispatch(10'000'000);
    const int64_t started_at = newest_position;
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
