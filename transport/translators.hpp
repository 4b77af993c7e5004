#pragma once
// Message <-> signal translators, written once: every process main, the lockstep-over-LCM path, the
// monitor's ingest and `servo replay` convert LCM messages (lcmtypes/) to the neutral loop signals
// (common/loop_signals.hpp) and back here and nowhere else. They only copy: validation (sender, seq
// window, finiteness, sizes) is the receiving node's rule. A size field outside its array's bounds
// is passed through unchanged so that the node refuses and counts it; the arrays are copied whole,
// so a bad size never reads or writes outside them. Real-time safe: no allocation for the
// fixed-size types.
#include <atomic>
#include <functional>

#include "common/loop_signals.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "plant/emulator.hpp"
#include "transport/lcm_bus.hpp"
#include "transport/loop_transport.hpp"

namespace hddservo::transport {

void to_message(const MeasuredPosition& s, hddservo::position_t& m) noexcept;
void from_message(const hddservo::position_t& m, MeasuredPosition& s) noexcept;

// Sub-samples u[i] for i >= n_u and predictions past n_ahead go out as 0.
void to_message(const ControlAnswer& s, hddservo::control_t& m) noexcept;
void from_message(const hddservo::control_t& m, ControlAnswer& s) noexcept;

void to_message(const ReferenceRun& s, hddservo::reference_t& m) noexcept;
void from_message(const hddservo::reference_t& m, ReferenceRun& s) noexcept;

void to_message(const SeekRequest& s, hddservo::seek_command_t& m) noexcept;
void from_message(const hddservo::seek_command_t& m, SeekRequest& s) noexcept;

// Subscribes to `channel` for messages of type Msg and hands each one, translated, to `on_signal`
// (called on the thread that handles the bus; the signal is a preallocated member, nothing
// allocates). A message that is not a Msg is counted in `wrong_type`.
template <typename Msg, typename Signal>
class SignalSubscription {
 public:
  SignalSubscription(LcmBus& bus, const char* channel, std::atomic<int64_t>& wrong_type,
                     std::function<void(const Signal&)> on_signal)
      : wrong_type_(wrong_type),
        on_signal_(std::move(on_signal)),
        sub_(bus, channel, [this](const Msg* m, const char*, int64_t) {
          if (m == nullptr) return void(wrong_type_.fetch_add(1, std::memory_order_relaxed));
          from_message(*m, signal_);
          on_signal_(signal_);
        }) {}

 private:
  std::atomic<int64_t>& wrong_type_;
  std::function<void(const Signal&)> on_signal_;
  Signal signal_{};
  TypedSubscription<Msg, std::function<void(const Msg*, const char*, int64_t)>> sub_;
};

// A typed subscription on a hot channel: decodes into a preallocated message (its arrays reserved),
// translates into the node's signal (transport/translators.hpp's from_message) and hands it on;
// bytes that are not a Msg count in `wrong_type`.
template <typename Msg, typename Signal>
class HotSubscription {
 public:
  HotSubscription(LoopTransport& transport, HotChannel channel, std::atomic<int64_t>& wrong_type,
                  std::function<void(const Signal&)> on_signal, Wake wake = Wake::on_message)
      : wrong_type_(wrong_type), on_signal_(std::move(on_signal)) {
    reserve_arrays(msg_);
    transport.subscribe(
        channel,
        [this](const uint8_t* data, int size) {
          if (!decode_checked(msg_, data, size))
            return void(wrong_type_.fetch_add(1, std::memory_order_relaxed));
          from_message(msg_, signal_);
          on_signal_(signal_);
        },
        wake);
  }
  // Registered by address with the transport: never copied or moved.
  HotSubscription(const HotSubscription&) = delete;
  HotSubscription& operator=(const HotSubscription&) = delete;

 private:
  std::atomic<int64_t>& wrong_type_;
  std::function<void(const Signal&)> on_signal_;
  Msg msg_{};
  Signal signal_{};
};

// The plant's truth goes out in batches of consecutive samples (plant_truth_t holds 25): nothing in
// the loop waits for it, and one message per sample would double the loopback traffic.
class TruthBatcher {
 public:
  static constexpr int kBatch = 25;
  explicit TruthBatcher(int32_t sender_id, uint64_t launch_key = 0) {
    msg_.sender_id = sender_id;
    msg_.launch_key = static_cast<int64_t>(launch_key);
  }
  // Adds sample k, with the measured position that went out for it in position_t (after the
  // sensor's fault stage), the sample published before it (-1: none) and the control answering that
  // one if it had come by k's tick (nullptr: a deadline miss). When the batch was full, or k does
  // not follow it (a skipped sample starts a new batch), the finished batch is returned first to be
  // published; else nullptr.
  hddservo::plant_truth_t* add(int64_t k, const plant::PlantSample& s, double measured_position,
                               int64_t previous_seq, const ControlAnswer* answer) noexcept;
  // The partial batch at the end of a run (nullptr when empty); publish it, then it is empty.
  hddservo::plant_truth_t* flush() noexcept;
  hddservo::plant_truth_t& message() noexcept { return msg_; }

 private:
  hddservo::plant_truth_t msg_{};
  hddservo::plant_truth_t out_{};
};

}  // namespace hddservo::transport
