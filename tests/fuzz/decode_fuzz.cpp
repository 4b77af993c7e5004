// libFuzzer target: transport::decode_checked (transport/message_arrays.hpp), the one decode of
// every message type, as every receiver calls it: into a reused message of each type, kind picking
// the type. Invariants: it never throws (an exception would end the target) and never allocates
// more than the protocol allows (ASan's and libFuzzer's malloc limits); a message it accepts is
// exactly as long as its own encoding says, and its arrays hold exactly the counts it declares
// (nothing kept from an earlier one).
#include <cstdint>

#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "tests/fuzz/fuzz_frames.hpp"

using namespace hddservo;

namespace {

template <typename Msg>
bool decoded(const fuzz::Frame& f, Msg& m) {
  return transport::decode_checked(m, f.data, f.size);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hddservo::control_t control{};
  transport::reserve_arrays(control);
  hddservo::loop_timing_t timing{};
  hddservo::pes_spectrum_t spectrum{};
  hddservo::event_t event{};
  hddservo::position_t position{};
  hddservo::plant_truth_t truth{};
  hddservo::reference_t reference{};
  hddservo::seek_command_t seek{};
  fuzz::for_each_frame(data, size, [&](const fuzz::Frame& f) {
    switch (f.kind % 8) {
      case 0:
        if (decoded(f, control)) {
          HDD_FUZZ_CHECK(control.n_ahead_values >= 0 &&
                         control.n_ahead_values <= transport::kMaxAheadValues);
          HDD_FUZZ_CHECK(control.u_ahead.size() == static_cast<size_t>(control.n_ahead_values));
          HDD_FUZZ_CHECK(control.getEncodedSize() == f.size);
        }
        break;
      case 1:
        if (decoded(f, timing)) {
          HDD_FUZZ_CHECK(timing.n_bins >= 0);
          HDD_FUZZ_CHECK(timing.wake_latency.size() == static_cast<size_t>(timing.n_bins));
          HDD_FUZZ_CHECK(timing.exec_time.size() == static_cast<size_t>(timing.n_bins));
          HDD_FUZZ_CHECK(int64_t{16} * timing.n_bins <= f.size);
        }
        break;
      case 2:
        if (decoded(f, spectrum)) {
          HDD_FUZZ_CHECK(spectrum.n >= 0 && spectrum.n_peaks >= 0);
          HDD_FUZZ_CHECK(spectrum.asd.size() == static_cast<size_t>(spectrum.n));
          HDD_FUZZ_CHECK(spectrum.peak_3sigma.size() == static_cast<size_t>(spectrum.n_peaks));
          HDD_FUZZ_CHECK(int64_t{24} * spectrum.n + int64_t{16} * spectrum.n_peaks <= f.size);
        }
        break;
      case 3:
        if (decoded(f, event))
          HDD_FUZZ_CHECK(static_cast<int64_t>(event.process.size() + event.kind.size() +
                                              event.text.size()) <= f.size);
        break;
      case 4:
        if (decoded(f, position)) HDD_FUZZ_CHECK(position.getEncodedSize() == f.size);
        break;
      case 5:
        if (decoded(f, truth)) HDD_FUZZ_CHECK(truth.getEncodedSize() == f.size);
        break;
      case 6:
        if (decoded(f, reference)) HDD_FUZZ_CHECK(reference.getEncodedSize() == f.size);
        break;
      default:
        if (decoded(f, seek)) HDD_FUZZ_CHECK(seek.getEncodedSize() == f.size);
    }
  });
  return 0;
}
