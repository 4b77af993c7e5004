#pragma once
// The signals that cross process boundaries in the servo loop, as plain structs: what the plant
// measures, what the controller answers, what the reference generator streams, what a user
// commands. Every process library, `servo sim` and the transport translators speak these; none of
// them includes another process's headers for them (docs/architecture.md: one neutral header).
//
// Units follow the plant: positions in its output unit (track or um), inputs in its input unit (A
// or V), times in CLOCK_MONOTONIC nanoseconds.
#include <cstdint>

#include "common/reference.hpp"

namespace hddservo {

// Sender ids (the messages' `sender_id` field): one per process role.
enum SenderId : int32_t {
  kPlant = 1,
  kController = 2,
  kRefgen = 3,
  kMonitor = 4,
  kLauncher = 5,
  kBridge = 6,
  kRelay = 7
};

inline constexpr int kMaxSubsteps = 4;  // control updates per sample at most (control_t.u)
inline constexpr int kMaxAhead = 8;     // control-ahead horizon [samples] (control_t.u_ahead)

enum class LawMode : int8_t { follow = 0, seek = 1, settle = 2 };

// y_k: the measured position of sample k, published by the plant at t_k.
struct MeasuredPosition {
  int64_t seq = 0;  // sample index k
  int32_t sender_id = 0;
  int64_t t_sent_ns = 0;    // publication time [ns]
  int64_t t_sample_ns = 0;  // intended sample instant t_0 + k T' [ns]
  double position = 0.0;    // y_k with sensor noise [output unit]
  int32_t misses = 0;       // the plant's deadline misses so far
  uint64_t launch_key = 0;  // the launch's key (common/launch_key.hpp); a node refuses another
};

// u_k as a law computes it.
struct ControlOutput {
  int n_u = 1;                  // sub-samples in u (the plant's control_substeps)
  double u[kMaxSubsteps] = {};  // [A or V], before the amplifier's saturation
  LawMode mode = LawMode::follow;
  bool saturated = false;
  // Control-ahead (optional): the law's predictions of its next outputs u_{k+1} .. u_{k+n_ahead},
  // made from y_k alone. When controls miss their deadlines the plant applies them in order instead
  // of holding u_k: a held seek current at a profile's switch would throw the head off the profile.
  // n_ahead = 0: the plant holds u_k.
  int n_ahead = 0;
  double u_ahead[kMaxAhead][kMaxSubsteps] = {};
};

// The controller's answer to sample k: u_k plus what the monitor wants to see of it.
struct ControlAnswer {
  int64_t seq = 0;  // the sample k this answers
  int32_t sender_id = 0;
  int64_t t_sent_ns = 0;
  ControlOutput out;
  double reference = 0.0;    // r_k the law tracked [output unit]
  double error = 0.0;        // r_k - y_k [output unit]
  int32_t missing_refs = 0;  // samples so far with no reference (the last one was held)
  uint64_t launch_key = 0;   // the launch's key (common/launch_key.hpp)
};

// One reference covering samples seq .. last_seq (a moving profile: one sample; a held target: a
// run).
struct ReferenceRun {
  int64_t seq = 0;
  int64_t last_seq = 0;
  int32_t sender_id = 0;
  int64_t t_sent_ns = 0;
  Reference ref;
  uint64_t launch_key = 0;  // the launch's key (common/launch_key.hpp)
};

// A user's or the launcher's request to move the head.
struct SeekRequest {
  int64_t id = 0;  // command id, unique per sender
  int32_t sender_id = 0;
  int64_t start_seq = -1;  // first sample of the seek; -1: as soon as possible
  double target = 0.0;     // [output unit]
};

}  // namespace hddservo
