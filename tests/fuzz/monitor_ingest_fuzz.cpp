// libFuzzer target: the monitor's ingest (transport/monitor_ingest.hpp), shared by the live monitor
// and `servo replay`: LCM bytes of any project channel -> decode -> translators -> TraceBuilder.
// Frames: the kind picks the channel (position, truth, control, reference, timing, event, or a
// channel of no project type). At the end the trace and the message counts are built, as the
// summary does. Invariants: a message that does not decode is counted as unknown; the trace never
// holds more samples than the run.
#include <cstdint>

#include "monitor/trace_builder.hpp"
#include "tests/fuzz/fuzz_frames.hpp"
#include "transport/lcm_bus.hpp"
#include "transport/monitor_ingest.hpp"

using namespace hddservo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* const kChannels[] = {channel::position,   channel::truth,  channel::control,
                                          channel::reference,  channel::timing, channel::event,
                                          "HDD_SOMETHING_ELSE"};
  constexpr int64_t kSamples =
      2000;  // a short run keeps each input fast; bounds are what is checked
  monitor::TraceBuilder builder(2e-4, kSamples);
  int64_t refused = 0, events = 0;
  fuzz::for_each_frame(data, size, [&](const fuzz::Frame& f) {
    const char* ch = kChannels[f.kind % 7];
    const int64_t unknown_before = builder.counts().unknown;
    const bool ok = monitor::ingest(builder, ch, f.data, f.size,
                                    [&](const monitor::EventRecord&) { ++events; });
    if (!ok) ++refused;
    if (!ok && f.kind % 7 != 6) HDD_FUZZ_CHECK(builder.counts().unknown == unknown_before + 1);
  });
  const monitor::Trace trace = builder.finish();
  HDD_FUZZ_CHECK(static_cast<int64_t>(trace.measured.size()) <= kSamples);
  HDD_FUZZ_CHECK(builder.counts().events == events);
  monitor::Summary summary;
  monitor::add_message_counts(summary, builder);
  (void)builder.skipped_runs();
  (void)builder.recent_following_3sigma(1000);
  return 0;
}
