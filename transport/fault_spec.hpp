#pragma once
// `servo stress --fault SPEC` (README, "Fault injection"): one injectable fault per spec. The
// launcher parses every spec before anything starts (a malformed one is an error naming it and what
// was expected), carries out the process faults itself and hands each loop fault to the process
// that owns it (`--fault SPEC` on that process's command line), which parses it again with the same
// rules.
//
//   kill:PROC@T                  SIGKILL to PROC at T s after sample 0
//   stop:PROC@T+D                SIGSTOP to PROC at T, SIGCONT at T + D [s]
//     PROC: plant, controller, refgen, monitor, bridge (the bridge only over shm), relay (only
//     --split:
//           the link between the drive and the host)
//   drop:CHAN:RATE[:seed=N]      on the publishing side of CHAN (position: plant, control:
//   controller, dup:CHAN:RATE[:seed=N]       reference: refgen) each message is dropped / sent
//   twice / swapped with reorder:CHAN:RATE[:seed=N]   the next one with probability RATE in (0, 1],
//   decided per seq from the
//                                seed (default: the scenario's seed) by common/rng.hpp
//   nan-control:every=N          the controller's answer to every sample k with k mod N = 0 carries
//   u = NaN future-control:every=N       ... carries seq k + 10^9 (a far-future seq)
//   rogue:control:count=N[:kind=K][@T]  a separate process publishes N messages on HDD_CONTROL from
//   T
//                                (default 0.5 s); K: mixed (default: wrong sender, bad size n_u = 0
//                                and garbage bytes in turn), negative-count (86-byte controls
//                                declaring n_ahead_values = -1), future-no-ahead (well-formed, no
//                                predictions, seq 10^9 past the newest position)
//   rogue:position:count=N[@T]   ... N positions on HDD_POSITION from the plant's sender id,
//   position NaN,
//                                each for the sample after the newest one (ahead of the plant's
//                                own)
//   stuck-sensor@T+D             the plant's measured position is frozen at its value before T for
//   D s glitch@T:tracks=N            the measured position of the sample at T is off by N output
//   units
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "transport/loop_transport.hpp"

namespace hddservo::transport {

enum class FaultKind : uint8_t {
  kill,
  stop,
  drop,
  duplicate,
  reorder,
  nan_control,
  future_control,
  rogue,
  stuck_sensor,
  glitch
};
const char* to_string(FaultKind kind) noexcept;  // the spec's own word: kill, stop, drop, dup, ...

struct FaultSpec {
  std::string text;  // as given
  FaultKind kind = FaultKind::kill;
  std::string process;  // kill, stop: the target; loop faults: the process that injects them
  HotChannel channel = HotChannel::control;  // drop, dup, reorder, rogue
  double at_s = 0.0;        // kill, stop, rogue, stuck-sensor, glitch [s after sample 0]
  double duration_s = 0.0;  // stop, stuck-sensor [s]
  double rate = 0.0;        // drop, dup, reorder: probability per message
  int64_t every = 0;        // nan-control, future-control
  int64_t count = 0;        // rogue
  std::string rogue_kind;   // rogue: mixed, negative-count, future-no-ahead (control);
                            // spoof-position, nan-position
  double offset = 0.0;      // glitch [output unit]
  bool has_seed = false;
  uint64_t seed = 0;
};

// The far-future offset of future-control: no run has 10^9 samples.
inline constexpr int64_t kFutureSeqOffset = 1'000'000'000;

struct FaultSpecError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses one spec; throws FaultSpecError("--fault 'TEXT': expected ..., got ...").
FaultSpec parse_fault(const std::string& text);
std::vector<FaultSpec> parse_faults(const std::vector<std::string>& texts);

// Checks the specs against the run (duration [s], whether the bridge and the relay exist) and
// against each other (per channel the three rates sum to at most 1); throws FaultSpecError naming
// the spec.
void check_faults(const std::vector<FaultSpec>& faults, double duration_s, bool has_bridge,
                  bool has_relay = false);

// The specs among `faults` that process `process` injects itself (loop faults), as given.
std::vector<std::string> faults_for(const std::vector<FaultSpec>& faults,
                                    const std::string& process);

}  // namespace hddservo::transport
