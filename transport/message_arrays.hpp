#pragma once
// Every decode of an LCM message in the tree goes through decode_checked (below): the receivers of
// the hot channels (translators.hpp, lcm_bus.hpp), the monitor's ingest and `servo replay`
// (monitor_ingest), the tools and the fuzz targets. LCM 1.3.1's generated decoder is not safe on
// hostile bytes:
//   - it resizes a std::vector to a declared count before checking the bytes hold it, so a negative
//   count
//     resizes to 2^64 - n (std::length_error) and a huge one allocates count x 8 bytes for a
//     message of 86;
//   - a string's declared length of 0 or less assigns 2^64 - 1 characters (std::length_error);
//   - a count of 0 skips the resize, so a message decoded into a reused object keeps the previous
//     message's array elements.
// So the bytes are first walked against the type's layout (wire_sizes_ok: every count >= 0 and
// within the protocol, every string length >= 1, and the message exactly as long as its fields),
// the arrays of the target are cleared (clear() keeps the capacity: no allocation), and any
// exception left is a bad message, never an exit. Real-time use: a control_t the real-time side
// decodes into is given the protocol's maximum capacity at start-up (reserve_arrays), so decoding a
// valid one never allocates.
#include <cstdint>

#include "common/loop_signals.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"

namespace hddservo::transport {

inline constexpr int kMaxAheadValues =
    kMaxAhead * kMaxSubsteps;  // control_t.n_ahead_values at most

template <typename Msg>
void reserve_arrays(Msg&) noexcept {}
inline void reserve_arrays(hddservo::control_t& m) { m.u_ahead.reserve(kMaxAheadValues); }

// Empties the variable-length arrays (capacity kept), so that a decode into a reused message leaves
// nothing of the previous one: LCM's decoder does not touch an array whose count is 0.
template <typename Msg>
void clear_arrays(Msg&) noexcept {}
inline void clear_arrays(hddservo::control_t& m) noexcept { m.u_ahead.clear(); }
inline void clear_arrays(hddservo::loop_timing_t& m) noexcept {
  m.wake_latency.clear();
  m.exec_time.clear();
}
inline void clear_arrays(hddservo::pes_spectrum_t& m) noexcept {
  m.frequency_hz.clear();
  m.asd.clear();
  m.cumulative_3sigma.clear();
  m.peak_hz.clear();
  m.peak_3sigma.clear();
}

// An LCM-encoded message's fields are big-endian after its 8-byte fingerprint. Every hot message
// (lcmtypes/: position_t, control_t, reference_t, plant_truth_t) begins with int64 seq, so its seq
// is at bytes 8..15; position_t, control_t and plant_truth_t go on with int32 sender_id, int64
// t_mono_ns and int64 launch_key, so their publication time is at bytes 20..27 and their launch key
// at bytes 28..35 (reference_t has int64 last_seq before them: 8 bytes later).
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

// Walks an LCM encoding field by field: fixed-size fields are skipped, counts and string lengths
// read (big-endian, signed). Any step past the end, a negative count or a string length below 1
// (LCM counts the terminating NUL) makes the walk fail for good.
class WireWalk {
 public:
  WireWalk(const uint8_t* data, int size) noexcept : data_(data), size_(size < 0 ? 0 : size) {}
  void skip(int64_t bytes) noexcept {
    if (bytes < 0 || bytes > size_ - at_) ok_ = false;
    if (ok_) at_ += bytes;
  }
  // A signed count of `bytes` (1, 2 or 4) bytes; -1 (and the walk failed) when short or negative.
  int64_t count(int bytes) noexcept {
    if (!ok_ || bytes > size_ - at_) return ok_ = false, -1;
    uint32_t u = 0;
    for (int i = 0; i < bytes; ++i) u = (u << 8) | data_[at_ + i];
    at_ += bytes;
    const int shift = 32 - 8 * bytes;
    const auto v =
        static_cast<int64_t>(static_cast<int32_t>(u << shift) >> shift);  // sign-extended
    if (v < 0) ok_ = false;
    return ok_ ? v : -1;
  }
  // A string: int32 length including the NUL, then that many bytes.
  void string() noexcept {
    const int64_t n = count(4);
    if (n < 1) ok_ = false;
    skip(n);
  }
  bool ok() const noexcept { return ok_; }
  // The walk consumed every byte and nothing more: the bytes are exactly one message of the layout.
  bool whole() const noexcept { return ok_ && at_ == size_; }

 private:
  const uint8_t* data_;
  int64_t size_;
  int64_t at_ = 0;
  bool ok_ = true;
};

inline constexpr int kFingerprintBytes = 8;
// Byte layout of control_t (LCM encoding: 8-byte fingerprint, then big-endian fields in order): the
// fixed part ends with n_ahead_values (int16) at bytes 92..93, and u_ahead's doubles follow. The
// documented layout; control_fixed_bytes() below is the generated type's, and a test holds them
// equal.
inline constexpr int kControlFixedBytes = 94;
// The bytes of the fixed part of control_t: every field before u_ahead, n_ahead_values (int16) its
// last two. Taken from the generated type (an empty control's encoded size), so that a field added
// to lcmtypes/control_t.lcm before n_ahead_values moves it with no edit here. (An empty control
// allocates nothing, and the compiler folds the sum of its field sizes to a constant.)
inline int control_fixed_bytes() noexcept { return hddservo::control_t{}.getEncodedSize(); }

// Whether `size` bytes can be decoded as a Msg without the decoder allocating more than the
// protocol allows or throwing: the type's counts and string lengths walked as lcmtypes/ lays them
// out. Types with only fixed-size fields are safe for LCM's decoder as they are (it checks every
// length).
template <typename Msg>
bool wire_sizes_ok(const uint8_t*, int) noexcept {
  return true;
}
// control_t: the fixed part, n_ahead_values in 0..32, then exactly that many doubles.
template <>
inline bool wire_sizes_ok<hddservo::control_t>(const uint8_t* data, int size) noexcept {
  WireWalk w(data, size);
  w.skip(control_fixed_bytes() - 2);
  const int64_t n = w.count(2);
  if (n > kMaxAheadValues) return false;
  w.skip(8 * n);
  return w.whole();
}
// loop_timing_t (lcmtypes/loop_timing_t.lcm): seq 8, sender_id 4, t_mono_ns 8, process, realtime 1,
// nine int64 72, bin_ns 4, n_bins, wake_latency[n_bins], three int64 24, exec_time[n_bins], three
// int64.
template <>
inline bool wire_sizes_ok<hddservo::loop_timing_t>(const uint8_t* data, int size) noexcept {
  WireWalk w(data, size);
  w.skip(kFingerprintBytes + 8 + 4 + 8);
  w.string();
  w.skip(1 + 9 * 8 + 4);
  const int64_t n_bins = w.count(4);
  w.skip(8 * n_bins + 24);
  w.skip(8 * n_bins + 24);
  return w.whole();
}
// event_t: seq 8, sender_id 4, t_mono_ns 8, process, kind, ref_id 8, text.
template <>
inline bool wire_sizes_ok<hddservo::event_t>(const uint8_t* data, int size) noexcept {
  WireWalk w(data, size);
  w.skip(kFingerprintBytes + 8 + 4 + 8);
  w.string();
  w.string();
  w.skip(8);
  w.string();
  return w.whole();
}
// pes_spectrum_t: seq 8, sender_id 4, t_mono_ns 8, window_samples 4, resolution_hz 8, total_3sigma
// 8, n (int32), three double[n], n_peaks (int8), two double[n_peaks].
template <>
inline bool wire_sizes_ok<hddservo::pes_spectrum_t>(const uint8_t* data, int size) noexcept {
  WireWalk w(data, size);
  w.skip(kFingerprintBytes + 8 + 4 + 8 + 4 + 8 + 8);
  const int64_t n = w.count(4);
  w.skip(3 * 8 * n);
  const int64_t n_peaks = w.count(1);
  w.skip(2 * 8 * n_peaks);
  return w.whole();
}

// The one checked decode of `size` bytes into `msg`: true when they are a whole Msg (fingerprint,
// sizes and layout); false for anything else, whatever the bytes, never an exception. After a false
// `msg` holds no array elements of an earlier message; its fields are unspecified.
template <typename Msg>
bool decode_checked(Msg& msg, const void* data, int size) noexcept {
  const auto* bytes = static_cast<const uint8_t*>(data);
  if (data == nullptr || size < 0 || !wire_sizes_ok<Msg>(bytes, size)) return false;
  clear_arrays(msg);
  try {
    return msg.decode(data, 0, size) == size;  // the fingerprint matches, and nothing is left over
  } catch (...) {  // std::length_error or std::bad_alloc from a layout the walk let through
    return false;
  }
}

}  // namespace hddservo::transport
