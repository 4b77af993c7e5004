// The monitor's ingest (live and replay) against messages no honest sender makes: cases of the fuzz
// target tests/fuzz/monitor_ingest_fuzz.cpp (README, "Fuzzing"), each a unit test here.
#include "transport/monitor_ingest.hpp"

#include <gtest/gtest.h>

#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <limits>
#include <vector>

#include "transport/lcm_bus.hpp"

#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::monitor {
namespace {

// A valid timing report of `bins` bins, encoded.
std::vector<uint8_t> timing_bytes(int32_t bins) {
  hddservo::loop_timing_t m{};
  m.process = "plant";
  m.sender_id = kPlant;
  m.cycles = 10;
  m.bin_ns = 1000;
  m.n_bins = bins;
  m.wake_latency.assign(static_cast<size_t>(bins), 2);
  m.exec_time.assign(static_cast<size_t>(bins), 3);
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

// The offset of n_bins in an encoded loop_timing_t whose process is "plant": hash 8, seq 8,
// sender_id 4, t_mono_ns 8, process 4 + 6, realtime 1, nine int64 72, bin_ns 4
// (lcmtypes/loop_timing_t.lcm).
constexpr size_t kNBinsOffset = 8 + 8 + 4 + 8 + 10 + 1 + 72 + 4;

void set_n_bins(std::vector<uint8_t>& b, int32_t n) {
  const uint32_t u = static_cast<uint32_t>(n);
  const uint8_t be[4] = {static_cast<uint8_t>(u >> 24), static_cast<uint8_t>(u >> 16),
                         static_cast<uint8_t>(u >> 8), static_cast<uint8_t>(u)};
  std::memcpy(b.data() + kNBinsOffset, be, 4);
}

// A truth batch's control answers fill only controls that are missing, and only from an entry the
// builder took: a second copy of the batch (a duplicate, or a rogue one with other answers) writes
// none, and an answer whose seq is not before its sample (a forged previous_seq) is ignored. The
// monitor takes only the launch's key (common/launch_key.hpp): a position with another is counted
// in bad_key and not taken, so the real one for that sample is not a duplicate; a builder told no
// key (a replay with no launch.key) takes the first hot message's.
TEST(MonitorIngest, AHotMessageWithAnotherLaunchKeyIsCountedAndNotTaken) {
  auto encoded = [](int64_t seq, double position, uint64_t key) {
    hddservo::position_t m{};
    m.seq = seq;
    m.sender_id = kPlant;
    m.position = position;
    m.launch_key = static_cast<int64_t>(key);
    std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
  };
  TraceBuilder b(2e-4, 100);
  b.expect_launch_key(7);
  const auto spoof = encoded(0, 150.0, 0), real = encoded(0, 100.0, 7);
  EXPECT_TRUE(ingest(b, "HDD_POSITION", spoof.data(), static_cast<int>(spoof.size()), nullptr));
  EXPECT_TRUE(ingest(b, "HDD_POSITION", real.data(), static_cast<int>(real.size()), nullptr));
  EXPECT_EQ(b.counts().bad_key, 1);
  EXPECT_EQ(b.counts().positions, 1);
  EXPECT_EQ(b.counts().duplicates, 0);
  ASSERT_GE(b.finish().size(), 1u);
  EXPECT_EQ(b.finish().measured[0], 100.0);
  TraceBuilder learner(2e-4, 100);
  EXPECT_TRUE(ingest(learner, "HDD_POSITION", real.data(), static_cast<int>(real.size()), nullptr));
  EXPECT_TRUE(
      ingest(learner, "HDD_POSITION", spoof.data(), static_cast<int>(spoof.size()), nullptr));
  EXPECT_EQ(learner.counts().bad_key, 1);
}

TEST(MonitorIngest, OnlyATakenTruthEntryStandsInForAMissingControl) {
  auto encode = [](const hddservo::plant_truth_t& m) {
    std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
  };
  hddservo::plant_truth_t m{};
  m.seq = 10;
  m.n = 3;
  m.previous_seq = 9;
  for (int i = 0; i < 3; ++i) {
    m.measured_position[i] = 100.0 + i;
    m.answered[i] = 1;
    m.answer_u0[i] = 0.5 + i;
    m.answer_reference[i] = 7.0;
  }
  TraceBuilder b(2e-4, 100);
  for (int64_t k = 0; k < 13; ++k) {
    b.on_position(k, 100.0);
    if (k != 5 && k != 9 && k != 11)
      b.on_control(k, 0.0, 7.0, 0, false);  // controls 5, 9 and 11 lost
  }
  const std::vector<uint8_t> first = encode(m);
  EXPECT_TRUE(ingest(b, channel::truth, first.data(), static_cast<int>(first.size()), nullptr));
  EXPECT_EQ(b.counts().controls_from_truth, 2)
      << "entry 0 answers 9 (previous_seq), entry 2 answers 11";
  hddservo::plant_truth_t rogue = m;
  rogue.previous_seq = 5;  // its entry 0 would answer the still missing control 5
  rogue.answer_u0[0] = rogue.answer_u0[2] = -99.0;
  const std::vector<uint8_t> again = encode(rogue);
  EXPECT_TRUE(ingest(b, channel::truth, again.data(), static_cast<int>(again.size()), nullptr));
  EXPECT_EQ(b.counts().duplicates, 3);
  const Trace t = b.finish();
  EXPECT_EQ(t.u[9], 0.5);
  EXPECT_EQ(t.u[11], 2.5);
  EXPECT_EQ(b.counts().controls_from_truth, 2) << "the copy wrote no control";
  EXPECT_EQ(b.gaps()["control"], nlohmann::json::parse("[[5, 1]]"));
  // A forged previous_seq at or past the batch's own first sample answers nothing.
  hddservo::plant_truth_t forged{};
  forged.seq = 20;
  forged.n = 1;
  forged.previous_seq = 20;
  forged.answered[0] = 1;
  forged.answer_u0[0] = 1.0;
  TraceBuilder f(2e-4, 100);
  const std::vector<uint8_t> bytes = encode(forged);
  EXPECT_TRUE(ingest(f, channel::truth, bytes.data(), static_cast<int>(bytes.size()), nullptr));
  EXPECT_EQ(f.counts().controls_from_truth, 0);
  // A batch at the end of int64 (seq + i would overflow) is one bad value and nothing else.
  hddservo::plant_truth_t edge = m;
  edge.seq = std::numeric_limits<int64_t>::max() - 3;
  const std::vector<uint8_t> edge_bytes = encode(edge);
  TraceBuilder e(2e-4, 100);
  EXPECT_TRUE(
      ingest(e, channel::truth, edge_bytes.data(), static_cast<int>(edge_bytes.size()), nullptr));
  EXPECT_EQ(e.counts().bad_values, 1);
  EXPECT_EQ(e.counts().positions_from_truth + e.counts().controls_from_truth, 0);
}

// Every field the monitor takes from a truth batch lands in the trace at its own sample: true
// position, velocity, applied input, output disturbance, the miss flag, the measured position (for
// a position message that never came) and the answering control (u0, reference, mode, saturation,
// for a control message that never came). Each entry's values are distinct; none is a default.
TEST(MonitorIngest, EveryFieldOfATruthBatchLandsInTheTraceAtItsSample) {
  hddservo::plant_truth_t m{};
  m.seq = 40;
  m.n = 25;
  m.previous_seq = 39;
  for (int i = 0; i < 25; ++i) {
    const double x = static_cast<double>(i);
    m.true_position[i] = 700.0 + 0.25 * x;
    m.velocity[i] = 1.0e4 - 11.0 * x;
    m.applied_u[i] = -0.05 + 0.002 * x;
    m.sensor_noise[i] = 3e-3 * x;
    m.output_disturbance[i] = 0.01 - 1e-3 * x;
    m.input_disturbance[i] = 2e-4 * x;
    m.control_missed[i] = i % 3 == 0 ? 1 : 0;
    m.measured_position[i] = 700.5 + 0.25 * x;
    m.answered[i] = 1;
    m.answer_u0[i] = 0.3 - 0.01 * x;
    m.answer_reference[i] = 690.0 + x;
    m.answer_mode[i] = static_cast<int8_t>(i % 2 == 0 ? LawMode::seek : LawMode::follow);
    m.answer_saturated[i] = i % 4 == 1 ? 1 : 0;
  }
  std::vector<uint8_t> bytes(static_cast<size_t>(m.getEncodedSize()));
  ASSERT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  TraceBuilder b(2e-4, 100);
  for (int64_t k = 0; k < 40; ++k) {
    b.on_position(k, 700.0);
    b.on_control(k, 0.0, 700.0, 0, false);
  }
  ASSERT_TRUE(ingest(b, channel::truth, bytes.data(), static_cast<int>(bytes.size()), nullptr));
  EXPECT_EQ(b.counts().positions_from_truth, 25);
  EXPECT_EQ(b.counts().controls_from_truth, 24) << "entry 0 answers 39, whose message came";
  const Trace t = b.finish();
  for (int i = 0; i < 25; ++i) {
    const auto k = static_cast<size_t>(40 + i);
    EXPECT_EQ(t.true_position[k], m.true_position[i]) << i;
    EXPECT_EQ(t.velocity[k], m.velocity[i]) << i;
    EXPECT_EQ(t.applied_u[k], m.applied_u[i]) << i;
    EXPECT_EQ(t.output_disturbance[k], m.output_disturbance[i]) << i;
    EXPECT_EQ(t.control_missed[k], m.control_missed[i]) << i;
    EXPECT_EQ(t.measured[k], m.measured_position[i]) << i;
    if (i == 0) continue;
    // Entry i answers sample 40 + i - 1.
    const size_t answered = k - 1;
    EXPECT_EQ(t.u[answered], m.answer_u0[i]) << i;
    EXPECT_EQ(t.reference[answered], m.answer_reference[i]) << i;
    EXPECT_EQ(t.mode[answered], m.answer_mode[i]) << i;
    EXPECT_EQ(t.saturated[answered], m.answer_saturated[i]) << i;
  }
  EXPECT_EQ(t.u[39], 0.0) << "39's own message is the record";
}

TEST(MonitorIngest, ATimingReportDecodesWithItsBins) {
  TraceBuilder b(2e-4, 100);
  const std::vector<uint8_t> bytes = timing_bytes(4);
  std::vector<uint8_t> check = bytes;
  set_n_bins(check, 4);
  ASSERT_EQ(check, bytes) << "the n_bins offset of this test is wrong";
  EXPECT_TRUE(ingest(b, channel::timing, bytes.data(), static_cast<int>(bytes.size()), nullptr));
  ASSERT_EQ(b.timing().size(), 1u);
  EXPECT_EQ(b.timing()[0].cycles, 10);
  EXPECT_EQ(b.counts().unknown, 0);
}

// loop_timing_t's bins are variable-length arrays: lcm-gen's decoder resizes them to n_bins before
// it checks that the bytes hold them, so n_bins = -1 would throw std::length_error out of the
// monitor's receive callback (the monitor dies), and a large n_bins in a 200-byte message would
// make it allocate n_bins * 16 bytes. Such a message is refused as not a timing report, and
// counted. Every field of a timing report reaches the monitor's LoopTimingStats: each a distinct
// value, none a default.
TEST(MonitorIngest, EveryFieldOfATimingReportIsTaken) {
  hddservo::loop_timing_t m{};
  m.process = "controller";
  m.sender_id = kController;
  m.realtime = 1;
  m.period_ns = 37879;
  m.cycles = 1001;
  m.overruns = 3;
  m.deadline_misses = 5;
  m.missing_inputs = 7;
  m.allocations = 11;
  m.last_seq = 999;
  m.refused_inputs = 13;
  m.skipped_inputs = 17;
  m.bin_ns = 500;
  m.n_bins = 3;
  m.wake_latency = {1, 2, 3};
  m.wake_overflow = 19;
  m.wake_max_ns = 123456;
  m.wake_max_seq = 77;
  m.exec_time = {4, 5, 6};
  m.exec_overflow = 23;
  m.exec_max_ns = 654321;
  m.exec_max_seq = 88;
  std::vector<uint8_t> bytes(static_cast<size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  TraceBuilder b(2e-4, 100);
  ASSERT_TRUE(ingest(b, channel::timing, bytes.data(), static_cast<int>(bytes.size()), nullptr));
  ASSERT_EQ(b.timing().size(), 1u);
  const std::vector<LoopTimingStats> timings =
      b.timing();  // by value: hold it, not a reference into a temporary
  const LoopTimingStats& t = timings[0];
  EXPECT_EQ(t.process, "controller");
  EXPECT_TRUE(t.realtime);
  EXPECT_EQ(t.period_ns, 37879);
  EXPECT_EQ(t.cycles, 1001);
  EXPECT_EQ(t.overruns, 3);
  EXPECT_EQ(t.deadline_misses, 5);
  EXPECT_EQ(t.missing_inputs, 7);
  EXPECT_EQ(t.allocations, 11);
  EXPECT_EQ(t.last_seq, 999);
  EXPECT_EQ(t.refused_inputs, 13);
  EXPECT_EQ(t.skipped_inputs, 17);
  EXPECT_EQ(t.wake.bin_ns(), 500);
  EXPECT_EQ(t.wake.bins()[2], 3);
  EXPECT_EQ(t.wake.overflow(), 19);
  EXPECT_EQ(t.wake.count(), 1 + 2 + 3 + 19);
  EXPECT_EQ(t.wake.max_ns(), 123456);
  EXPECT_EQ(t.wake.max_seq(), 77);
  EXPECT_EQ(t.exec.bins()[0], 4);
  EXPECT_EQ(t.exec.overflow(), 23);
  EXPECT_EQ(t.exec.max_ns(), 654321);
  EXPECT_EQ(t.exec.max_seq(), 88);
}

TEST(MonitorIngest, ATimingReportWhoseBinCountTheBytesCannotHoldIsRefusedWithoutAllocating) {
  for (int32_t n : {-1, -2147483647 - 1, 5, 1 << 24}) {
    TraceBuilder b(2e-4, 100);
    std::vector<uint8_t> bytes = timing_bytes(4);
    set_n_bins(bytes, n);
    bool ok = true;
    EXPECT_NO_THROW(
        ok = ingest(b, channel::timing, bytes.data(), static_cast<int>(bytes.size()), nullptr))
        << n;
    EXPECT_FALSE(ok) << n;
    EXPECT_EQ(b.counts().unknown, 1) << n;
    EXPECT_TRUE(b.timing().empty()) << n;
  }
}

template <typename Msg>
std::vector<uint8_t> encoded(const Msg& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
void put_be(std::vector<uint8_t>& b, size_t at, int64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i)
    b[at + static_cast<size_t>(i)] =
        static_cast<uint8_t>(static_cast<uint64_t>(v) >> (8 * (bytes - 1 - i)));
}

// The hostile control: the fixed part alone (94 bytes with the launch key) declaring n_ahead_values
// = -1. LCM's decoder resizes u_ahead to 2^64 - 1 and throws std::length_error out of the monitor's
// receive callback (over shm: vector::_M_default_append; over LCM, through liblcm's dispatch, its
// ringbuffer assertion): the monitor would die with no summary. It is one unknown message, as are
// the other counts the bytes cannot hold, and the monitor goes on.
TEST(MonitorIngest, AControlWithANegativeOrHugePredictionCountIsOneUnknownMessage) {
  hddservo::control_t c{};
  c.seq = 3;
  c.sender_id = kController;
  c.n_u = 1;
  std::vector<uint8_t> bytes = encoded(c);
  ASSERT_EQ(bytes.size(), static_cast<size_t>(transport::kControlFixedBytes));
  for (int16_t n : {int16_t{-1}, int16_t{-32768}, int16_t{30000}, int16_t{1}}) {
    put_be(bytes, transport::kControlFixedBytes - 2, n, 2);
    TraceBuilder b(2e-4, 100);
    bool ok = true;
    EXPECT_NO_THROW(
        ok = ingest(b, channel::control, bytes.data(), static_cast<int>(bytes.size()), nullptr))
        << n;
    EXPECT_FALSE(ok) << n;
    EXPECT_EQ(b.counts().unknown, 1) << n;
    EXPECT_EQ(b.counts().controls, 0) << n;
  }
  // The monitor goes on: the next, valid control is taken.
  TraceBuilder b(2e-4, 100);
  put_be(bytes, transport::kControlFixedBytes - 2, -1, 2);
  EXPECT_FALSE(ingest(b, channel::control, bytes.data(), static_cast<int>(bytes.size()), nullptr));
  const std::vector<uint8_t> good = encoded(c);
  EXPECT_TRUE(ingest(b, channel::control, good.data(), static_cast<int>(good.size()), nullptr));
  EXPECT_EQ(b.counts().controls, 1);
  EXPECT_EQ(b.counts().unknown, 1);
}

// A string's declared length counts its NUL, so it is at least 1: LCM's decoder assigned length - 1
// characters, and a length of 0 or less threw std::length_error (an event or a timing report whose
// process name declares 0 bytes). One unknown message each.
TEST(MonitorIngest, AStringWhoseDeclaredLengthIsBelowOneIsOneUnknownMessage) {
  hddservo::event_t e{};
  e.process = "refgen";
  e.kind = "seek_accepted";
  e.text = "seek 1";
  constexpr size_t kProcessLengthAt = 8 + 8 + 4 + 8;  // hash, seq, sender_id, t_mono_ns
  for (int32_t n : {0, -1, -2147483647 - 1}) {
    std::vector<uint8_t> ev = encoded(e);
    put_be(ev, kProcessLengthAt, n, 4);
    std::vector<uint8_t> timing = timing_bytes(4);
    put_be(timing, kProcessLengthAt, n, 4);
    TraceBuilder b(2e-4, 100);
    int events = 0;
    EXPECT_NO_THROW(EXPECT_FALSE(ingest(b, channel::event, ev.data(), static_cast<int>(ev.size()),
                                        [&](const EventRecord&) { ++events; })))
        << n;
    EXPECT_NO_THROW(EXPECT_FALSE(
        ingest(b, channel::timing, timing.data(), static_cast<int>(timing.size()), nullptr)))
        << n;
    EXPECT_EQ(b.counts().unknown, 2) << n;
    EXPECT_EQ(events, 0) << n;
    EXPECT_TRUE(b.timing().empty()) << n;
  }
}

// wire_sizes_ok walks every type with a variable-length part (control_t, loop_timing_t, event_t,
// pes_spectrum_t): a valid message passes; each negative count, a count past what the bytes hold,
// one byte more or one less does not; and decode_checked never throws on them.
TEST(DecodeChecked, EveryVariableLengthTypeRefusesNegativeCountsAndWrongLengths) {
  using transport::decode_checked;
  using transport::wire_sizes_ok;
  hddservo::pes_spectrum_t s{};
  s.n = 3;
  s.frequency_hz = {1, 2, 3};
  s.asd = {4, 5, 6};
  s.cumulative_3sigma = {7, 8, 9};
  s.n_peaks = 2;
  s.peak_hz = {1, 2};
  s.peak_3sigma = {3, 4};
  constexpr size_t kSpectrumNAt = 8 + 8 + 4 + 8 + 4 + 8 + 8;
  const size_t peaks_at = kSpectrumNAt + 4 + 3 * 3 * 8;
  const std::vector<uint8_t> spectrum = encoded(s);
  ASSERT_TRUE(
      wire_sizes_ok<hddservo::pes_spectrum_t>(spectrum.data(), static_cast<int>(spectrum.size())));
  hddservo::pes_spectrum_t back{};
  ASSERT_TRUE(decode_checked(back, spectrum.data(), static_cast<int>(spectrum.size())));
  EXPECT_EQ(back.peak_3sigma, s.peak_3sigma);
  struct Case {
    size_t at;
    int bytes;
    int64_t value;
  };
  for (const Case& c :
       {Case{kSpectrumNAt, 4, -1}, Case{kSpectrumNAt, 4, 4}, Case{kSpectrumNAt, 4, 1 << 28},
        Case{peaks_at, 1, -1}, Case{peaks_at, 1, 3}, Case{peaks_at, 1, -128}}) {
    std::vector<uint8_t> b = spectrum;
    put_be(b, c.at, c.value, c.bytes);
    EXPECT_FALSE(wire_sizes_ok<hddservo::pes_spectrum_t>(b.data(), static_cast<int>(b.size())))
        << c.at << " " << c.value;
    EXPECT_FALSE(decode_checked(back, b.data(), static_cast<int>(b.size())))
        << c.at << " " << c.value;
  }
  std::vector<uint8_t> timing = timing_bytes(4);
  for (int delta : {-1, 1}) {
    std::vector<uint8_t> b = spectrum, t = timing;
    b.resize(static_cast<size_t>(static_cast<int>(b.size()) + delta));
    t.resize(static_cast<size_t>(static_cast<int>(t.size()) + delta));
    EXPECT_FALSE(wire_sizes_ok<hddservo::pes_spectrum_t>(b.data(), static_cast<int>(b.size())))
        << delta;
    EXPECT_FALSE(wire_sizes_ok<hddservo::loop_timing_t>(t.data(), static_cast<int>(t.size())))
        << delta;
  }
  EXPECT_TRUE(
      wire_sizes_ok<hddservo::loop_timing_t>(timing.data(), static_cast<int>(timing.size())));
  hddservo::event_t e{};
  e.process = "p";
  const std::vector<uint8_t> ev = encoded(e);
  EXPECT_TRUE(wire_sizes_ok<hddservo::event_t>(ev.data(), static_cast<int>(ev.size())));
  EXPECT_FALSE(wire_sizes_ok<hddservo::event_t>(ev.data(), static_cast<int>(ev.size()) - 1));
  EXPECT_FALSE(decode_checked(e, nullptr, 0));
  EXPECT_FALSE(decode_checked(e, ev.data(), -5));
}

// A log of `n` position messages (seq 0 .. n-1) on HDD_POSITION, as the monitor writes it; returns
// each event's byte offset in the file and the file's size last.
std::vector<size_t> write_position_log(const std::string& path, int n) {
  lcm::LogFile log(path, "w");
  std::vector<size_t> at;
  for (int k = 0; k < n; ++k) {
    hddservo::position_t m{};
    m.seq = k;
    m.sender_id = kPlant;
    m.position = 1000.0 + k;
    const std::vector<uint8_t> bytes = encoded(m);
    at.push_back(static_cast<size_t>(ftello(log.getFilePtr())));
    lcm::LogEvent e;
    e.eventnum = k;
    e.timestamp = 1000 * k;
    e.channel = channel::position;
    e.datalen = static_cast<int32_t>(bytes.size());
    e.data = const_cast<uint8_t*>(bytes.data());
    log.writeEvent(&e);
  }
  std::fflush(log.getFilePtr());
  at.push_back(static_cast<size_t>(ftello(log.getFilePtr())));
  return at;
}
std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void write_file(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// One corrupt event in the middle of a log: liblcm's reader ends the log there (a channel length
// outside 1..999 or a negative data length), so `servo replay` on it would drop the rest and report
// the log as cut. The reader resynchronises on the next whole event: every other event is read, the
// corrupt event's bytes are counted exactly, and the sample it held is a gap. A corrupt length that
// still looks valid (data length too large or too small) is caught by the sync word that must
// follow the event.
TEST(LogReplay, ACorruptEventInTheMiddleIsSkippedAndCountedAndTheRestIsRead) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("hddservo_corrupt_" + std::to_string(::getpid()) + ".lcmlog"))
                               .string();
  constexpr int kEvents = 50, kCorrupt = 20;
  const std::vector<size_t> at = write_position_log(path, kEvents);
  const std::vector<uint8_t> clean = read_file(path);
  ASSERT_EQ(clean.size(), at.back());
  const size_t frame = at[kCorrupt + 1] - at[kCorrupt];
  const size_t data = frame - 28 - std::strlen(channel::position);
  struct Corruption {
    size_t offset;  // in the event's 28-byte header: 0 sync word, 20 channel length, 24 data length
    int64_t value;
    int64_t corrupt_bytes;
    int events_read, unknown;
  };
  // A data length of 3 leaves an event of 3 bytes (no position: unknown) followed by the rest of
  // its data.
  for (const Corruption c :
       {Corruption{20, 5000, static_cast<int64_t>(frame), kEvents - 1, 0},
        Corruption{20, 0, static_cast<int64_t>(frame), kEvents - 1, 0},
        Corruption{24, -1, static_cast<int64_t>(frame), kEvents - 1, 0},
        Corruption{24, 100000, static_cast<int64_t>(frame), kEvents - 1, 0},
        Corruption{24, static_cast<int64_t>(data + 200), static_cast<int64_t>(frame), kEvents - 1,
                   0},
        Corruption{24, 3, static_cast<int64_t>(data - 3), kEvents, 1},
        Corruption{0, 0x12345678, static_cast<int64_t>(frame), kEvents - 1, 0}}) {
    std::vector<uint8_t> b = clean;
    put_be(b, at[kCorrupt] + c.offset, c.value, 4);
    write_file(path, b);
    TraceBuilder builder(2e-4, kEvents);
    const LogReplay r = replay_log(path, builder);
    EXPECT_EQ(r.events_read, c.events_read) << c.offset << " " << c.value;
    EXPECT_EQ(r.corrupt_bytes, c.corrupt_bytes) << c.offset << " " << c.value;
    EXPECT_EQ(r.corrupt_runs, 1);
    EXPECT_EQ(r.truncated_bytes, 0);
    EXPECT_EQ(builder.counts().unknown, c.unknown);
    EXPECT_EQ(builder.counts().positions, kEvents - 1);
    EXPECT_EQ(builder.last_position_seq(), kEvents - 1);
    EXPECT_EQ(builder.gaps()["position"], nlohmann::json::parse("[[20, 1]]"))
        << c.offset << " " << c.value;
  }
  // A log cut in its last event is read to the event before, and is still cut (short of its last
  // sample).
  std::vector<uint8_t> cut(clean.begin(),
                           clean.begin() + static_cast<std::ptrdiff_t>(at[kEvents - 1] + 40));
  write_file(path, cut);
  TraceBuilder builder(2e-4, kEvents);
  const LogReplay r = replay_log(path, builder);
  EXPECT_EQ(r.events_read, kEvents - 1);
  EXPECT_EQ(r.corrupt_bytes, 0);
  EXPECT_EQ(r.truncated_bytes, 40);
  Summary s;
  add_completeness(s, builder, {.plant_stopped = true, .source = "the log"});
  EXPECT_FALSE(s["passed"].get<bool>());
  EXPECT_NE(s["failures"].dump().find("ends at sample 48 of 50"), std::string::npos)
      << s["failures"].dump();
  std::filesystem::remove(path);
}

// The hostile control (n_ahead_values = -1) in a log: LCM's decoder would kill `servo replay` as it
// would the monitor. It is one unknown message, and the events after it are read.
TEST(LogReplay, AHostileControlInTheLogIsOneUnknownMessage) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("hddservo_hostile_" + std::to_string(::getpid()) + ".lcmlog"))
                               .string();
  {
    lcm::LogFile log(path, "w");
    hddservo::control_t c{};
    c.seq = 1;
    c.sender_id = kController;
    c.n_u = 1;
    std::vector<uint8_t> bytes = encoded(c);
    put_be(bytes, transport::kControlFixedBytes - 2, -1, 2);
    hddservo::position_t p{};
    p.seq = 2;
    p.sender_id = kPlant;
    const std::vector<uint8_t> position = encoded(p);
    lcm::LogEvent e;
    e.eventnum = 0;
    e.timestamp = 0;
    e.channel = channel::control;
    e.datalen = static_cast<int32_t>(bytes.size());
    e.data = bytes.data();
    log.writeEvent(&e);
    e.channel = channel::position;
    e.datalen = static_cast<int32_t>(position.size());
    e.data = const_cast<uint8_t*>(position.data());
    log.writeEvent(&e);
  }
  TraceBuilder builder(2e-4, 10);
  LogReplay r;
  EXPECT_NO_THROW(r = replay_log(path, builder));
  EXPECT_EQ(r.events_read, 2);
  EXPECT_EQ(builder.counts().unknown, 1);
  EXPECT_EQ(builder.counts().positions, 1);
  std::filesystem::remove(path);
}

// The log is closed before the monitor's summary work (a 10-minute soak's took 12.8 s, and a launch
// that killed the monitor during it lost the log's last buffered events: replay counted 74 events,
// the run 75). After close_log() every message handled before it is on disk, whatever happens to
// the process, and none after it is logged.
TEST(MonitorIngest, CloseLogPutsEveryMessageHandledSoFarOnDiskAndLogsNoMore) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("hddservo_ingest_" + std::to_string(::getpid()) + ".lcmlog"))
                               .string();
  LcmBus bus("test", "memq://");
  TraceBuilder live(2e-4, 100);
  LiveIngest ingest(bus, live, nullptr, path, "HDD_NONE_.*");
  const std::vector<uint8_t> bytes = timing_bytes(4);
  ingest.on_message(channel::timing, bytes.data(), static_cast<int>(bytes.size()), 1);
  ingest.on_message(channel::timing, bytes.data(), static_cast<int>(bytes.size()), 2);
  ingest.close_log();
  {  // read while the ingest (and its process) still lives: nothing may wait in a buffer
    TraceBuilder replayed(2e-4, 100);
    EXPECT_EQ(replay_log(path, replayed).events_read, 2);
  }
  ingest.on_message(channel::timing, bytes.data(), static_cast<int>(bytes.size()), 3);
  TraceBuilder replayed(2e-4, 100);
  EXPECT_EQ(replay_log(path, replayed).events_read, 2) << "not logged after close_log";
  std::filesystem::remove(path);
}

// Logging a message makes no lseek system call: the bytes to write back are counted from each
// event's size, not asked of the stream (ftello on a write stream is an lseek; once per message
// at 26.4 kHz it was half the monitor's CPU). A child process whose lseek kills it (seccomp) logs
// 40,000 timing reports, 7 MB, through the 4 MB writeback pacing; the log then holds every one of
// them, the size the LCM log format gives (28 header bytes, the channel name, the data, per event).
TEST(MonitorIngest, LoggingMakesNoSeekAndTheLogHoldsEveryMessage) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "the seccomp filter here checks x86-64 system call numbers";
#else
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("hddservo_ingest_seek_" + std::to_string(::getpid()) + ".lcmlog"))
                               .string();
  constexpr int kMessages = 40000;
  const std::vector<uint8_t> bytes = timing_bytes(4);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    LcmBus bus("test", "memq://");
    TraceBuilder live(2e-4, 100);
    LiveIngest ingest(bus, live, nullptr, path, "HDD_NONE_.*");
    sock_filter filter[] = {
        BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_lseek, 0, 1),
        BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_KILL_PROCESS),
        BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
    };
    sock_fprog program{static_cast<unsigned short>(sizeof(filter) / sizeof(filter[0])), filter};
    if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0 ||
        ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) != 0)
      ::_exit(3);
    for (int i = 0; i < kMessages; ++i)
      ingest.on_message(channel::timing, bytes.data(), static_cast<int>(bytes.size()), i);
    ingest.close_log();
    ::_exit(ingest.log_error().empty() && ingest.logged() == kMessages ? 0 : 4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_FALSE(WIFSIGNALED(status))
      << "the child was killed by signal " << WTERMSIG(status) << " (SIGSYS: it made an lseek)";
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "3: no seccomp filter; 4: the log failed or lost messages";
  EXPECT_EQ(
      std::filesystem::file_size(path),
      static_cast<uintmax_t>(kMessages) * (28u + std::strlen(channel::timing) + bytes.size()));
  TraceBuilder replayed(2e-4, 100);
  EXPECT_EQ(replay_log(path, replayed).events_read, kMessages);
  std::filesystem::remove(path);
#endif
}

// A log that cannot be written (/dev/full: every write fails with ENOSPC) is not lost silently: the
// first failure names the file and the system's error and says the log is incomplete, and the
// messages still reach the builder.
TEST(MonitorIngest, ALogOnAFullDiskNamesTheFileAndTheErrorAndIngestGoesOn) {
  LcmBus bus("test", "memq://");
  TraceBuilder live(2e-4, 100);
  LiveIngest ingest(bus, live, nullptr, "/dev/full", "HDD_NONE_.*");
  const std::vector<uint8_t> bytes = timing_bytes(4);
  for (int i = 0; i < 3; ++i)
    ingest.on_message(channel::timing, bytes.data(), static_cast<int>(bytes.size()), i);
  ingest.close_log();  // the buffered messages meet the full disk here at the latest
  EXPECT_EQ(ingest.log_error().rfind(
                std::string("/dev/full: cannot write (") + std::strerror(ENOSPC) + ") after ", 0),
            0u)
      << ingest.log_error();
  EXPECT_NE(ingest.log_error().find("the log is incomplete"), std::string::npos)
      << ingest.log_error();
  ingest.on_message(channel::timing, bytes.data(), static_cast<int>(bytes.size()), 4);
  EXPECT_EQ(live.timing().size(), 1u) << "the timing reports were ingested";
}

}  // namespace
}  // namespace hddservo::monitor
