// libFuzzer target: `servo replay`'s reading of a log. The input is the bytes of an LCM log file
// (transport/lcm_log_reader.hpp, read from memory as it is from the mapped file), each event it
// takes ingested as `servo replay` does (monitor::ingest: decode_checked of every channel ->
// TraceBuilder). Invariants: every byte of the input is accounted for exactly once, as a taken
// event's frame, a corrupt byte or a truncated one; a taken event lies inside the input; the trace
// never holds more samples than the run; decoding never throws (an exception would end the target)
// and never allocates past the input.
#include <cstdint>
#include <string>

#include "monitor/trace_builder.hpp"
#include "tests/fuzz/fuzz_frames.hpp"
#include "transport/lcm_log_reader.hpp"
#include "transport/monitor_ingest.hpp"

using namespace hddservo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr int64_t kSamples = 2000;
  monitor::TraceBuilder builder(2e-4, kSamples);
  transport::LcmLogReader log(data, size);
  transport::LogEventView e;
  int64_t framed = 0, events = 0;
  std::string channel;
  while (log.next(e)) {
    HDD_FUZZ_CHECK(e.data >= data && e.data + e.size <= data + size);
    HDD_FUZZ_CHECK(!e.channel.empty() && e.channel.size() <= 999);
    framed +=
        static_cast<int64_t>(transport::LcmLogReader::kHeaderBytes + e.channel.size()) + e.size;
    ++events;
    if (e.channel.rfind("HDD_", 0) != 0) continue;
    channel.assign(e.channel);
    monitor::ingest(builder, channel, e.data, e.size, nullptr);
  }
  HDD_FUZZ_CHECK(framed + log.corrupt_bytes() + log.truncated_bytes() ==
                 static_cast<int64_t>(size));
  HDD_FUZZ_CHECK(log.corrupt_runs() <= log.corrupt_bytes());
  HDD_FUZZ_CHECK(events <= static_cast<int64_t>(size / transport::LcmLogReader::kHeaderBytes) + 1);
  const monitor::Trace trace = builder.finish();
  HDD_FUZZ_CHECK(static_cast<int64_t>(trace.measured.size()) <= kSamples);
  return 0;
}
