#pragma once
// The fuzz targets' input: a sequence of frames, each one message (or one action) for the node
// under test, so that one input drives a node through a history, as a run does, and not one message
// alone:
//   [kind: 1 byte][length: 2 bytes, little-endian][length bytes of LCM-encoded message]
// `kind` picks the channel (taken modulo the target's number of kinds); a frame cut short by the
// end of the input carries what is left. The seed corpus (tests/fuzz/corpus/, written by
// fuzz_seeds) holds valid messages of every kind framed this way.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::fuzz {

struct Frame {
  uint8_t kind = 0;
  const uint8_t* data = nullptr;
  int size = 0;
};

template <typename OnFrame>
void for_each_frame(const uint8_t* data, size_t size, OnFrame&& on_frame) {
  size_t at = 0;
  while (at < size) {
    Frame f;
    f.kind = data[at++];
    size_t len = 0;
    if (at + 2 <= size) {
      len = static_cast<size_t>(data[at]) | (static_cast<size_t>(data[at + 1]) << 8);
      at += 2;
    } else {
      at = size;
    }
    if (len > size - at) len = size - at;
    f.data = data + at;
    f.size = static_cast<int>(len);
    at += len;
    on_frame(f);
  }
}

// One frame holding `msg` encoded (for the seed writer).
template <typename Msg>
std::string frame(uint8_t kind, const Msg& msg) {
  std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  std::string out;
  out.push_back(static_cast<char>(kind));
  out.push_back(static_cast<char>(buf.size() & 0xff));
  out.push_back(static_cast<char>((buf.size() >> 8) & 0xff));
  out.append(buf.begin(), buf.end());
  return out;
}
// A frame carrying raw bytes (an action frame, e.g. a clock tick, or a message of no type).
inline std::string raw_frame(uint8_t kind, const std::string& bytes) {
  std::string out;
  out.push_back(static_cast<char>(kind));
  out.push_back(static_cast<char>(bytes.size() & 0xff));
  out.push_back(static_cast<char>((bytes.size() >> 8) & 0xff));
  return out + bytes;
}

// Decodes exactly `f` into `msg` as a subscription does (transport/translators.hpp,
// transport/lcm_bus.hpp): declared array sizes checked against the protocol before decoding
// (wire_sizes_ok: LCM's own decode sizes a vector by them, and a hostile n_ahead_values threw
// std::length_error here), then decoded; false when the bytes are not a Msg (what the subscriptions
// count as a wrong type and drop).
template <typename Msg>
bool decode(const Frame& f, Msg& msg) {
  return transport::decode_checked(msg, f.data, f.size);
}

// Aborts with a message: a violated invariant is a finding, as a crash is.
[[noreturn]] void invariant_failed(const char* what);
#define HDD_FUZZ_CHECK(cond)                                \
  do {                                                      \
    if (!(cond)) ::hddservo::fuzz::invariant_failed(#cond); \
  } while (0)

// The demo scenario (config/scenarios/demo.yaml), loaded once per fuzz process: the nodes under
// test are built from it as the processes build theirs.
const scenario::ScenarioSpec& demo_spec();

}  // namespace hddservo::fuzz
