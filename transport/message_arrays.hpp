#pragma once
// The one loop message with a variable-length array, control_t (its control-ahead predictions), decoded
// and encoded without allocating: LCM's generated code resizes a std::vector, which allocates only when
// the size exceeds the capacity. So a control_t that the real-time side fills or decodes into is given
// the protocol's maximum capacity at start-up (reserve_arrays), and the bytes of a received control are
// checked against that maximum before decoding (wire_sizes_ok): a hostile n_ahead_values of 30000 is
// refused as malformed instead of making the loop allocate 240 kB.
#include <cstdint>

#include "common/loop_signals.hpp"
#include "hddservo/control_t.hpp"

namespace hddservo::transport {

inline constexpr int kMaxAheadValues = kMaxAhead * kMaxSubsteps;  // control_t.n_ahead_values at most

template <typename Msg>
void reserve_arrays(Msg&) noexcept {}
inline void reserve_arrays(hddservo::control_t& m) { m.u_ahead.reserve(kMaxAheadValues); }

// An LCM-encoded message's fields are big-endian after its 8-byte fingerprint. Every hot message
// (lcmtypes/: position_t, control_t, reference_t, plant_truth_t) begins with int64 seq, so its seq is at
// bytes 8..15; position_t, control_t and plant_truth_t go on with int32 sender_id, int64 t_mono_ns and int64
// launch_key, so their publication time is at bytes 20..27 and their launch key at bytes 28..35
// (reference_t has int64 last_seq before them: 8 bytes later).
inline uint64_t wire_u64(const uint8_t* p) noexcept {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}
inline constexpr int kWireSeqOffset = 8, kWireSentOffset = 20, kWireKeyOffset = 28;
// The seq of a hot message's bytes, -1 when they are too short to hold one.
inline int64_t wire_seq(const uint8_t* data, int size) noexcept {
  return size < kWireSeqOffset + 8 ? -1 : static_cast<int64_t>(wire_u64(data + kWireSeqOffset));
}

// Byte layout of control_t (LCM encoding: 8-byte fingerprint, then big-endian fields in order): the
// fixed part ends with n_ahead_values (int16) at bytes 92..93, and u_ahead's doubles follow.
inline constexpr int kControlFixedBytes = 94;

template <typename Msg>
bool wire_sizes_ok(const uint8_t*, int) noexcept {
  return true;
}
template <>
inline bool wire_sizes_ok<hddservo::control_t>(const uint8_t* data, int size) noexcept {
  if (size < kControlFixedBytes) return false;
  const int n = static_cast<int16_t>((data[kControlFixedBytes - 2] << 8) | data[kControlFixedBytes - 1]);
  return n >= 0 && n <= kMaxAheadValues && size == kControlFixedBytes + 8 * n;
}

}  // namespace hddservo::transport
