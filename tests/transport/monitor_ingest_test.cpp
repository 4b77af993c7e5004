// The monitor's ingest (live and replay) against messages no honest sender makes: found by the fuzz
// target tests/fuzz/monitor_ingest_fuzz.cpp (README, "Fuzzing"), kept here as regression tests.
#include "transport/monitor_ingest.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include "transport/lcm_bus.hpp"

#include "hddservo/loop_timing_t.hpp"
#include "hddservo/plant_truth_t.hpp"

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

// The offset of n_bins in an encoded loop_timing_t whose process is "plant": hash 8, seq 8, sender_id 4,
// t_mono_ns 8, process 4 + 6, realtime 1, nine int64 72, bin_ns 4 (lcmtypes/loop_timing_t.lcm).
constexpr size_t kNBinsOffset = 8 + 8 + 4 + 8 + 10 + 1 + 72 + 4;

void set_n_bins(std::vector<uint8_t>& b, int32_t n) {
  const uint32_t u = static_cast<uint32_t>(n);
  const uint8_t be[4] = {static_cast<uint8_t>(u >> 24), static_cast<uint8_t>(u >> 16), static_cast<uint8_t>(u >> 8),
                         static_cast<uint8_t>(u)};
  std::memcpy(b.data() + kNBinsOffset, be, 4);
}

// A truth batch's control answers fill only controls that are missing, and only from an entry the
// builder took: a second copy of the batch (a duplicate, or a rogue one with other answers) writes none,
// and an answer whose seq is not before its sample (a forged previous_seq) is ignored.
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
    if (k != 5 && k != 9 && k != 11) b.on_control(k, 0.0, 7.0, 0, false);  // controls 5, 9 and 11 lost
  }
  const std::vector<uint8_t> first = encode(m);
  EXPECT_TRUE(ingest(b, channel::truth, first.data(), static_cast<int>(first.size()), nullptr));
  EXPECT_EQ(b.counts().controls_from_truth, 2) << "entry 0 answers 9 (previous_seq), entry 2 answers 11";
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
  EXPECT_TRUE(ingest(e, channel::truth, edge_bytes.data(), static_cast<int>(edge_bytes.size()), nullptr));
  EXPECT_EQ(e.counts().bad_values, 1);
  EXPECT_EQ(e.counts().positions_from_truth + e.counts().controls_from_truth, 0);
}

// Every field the monitor takes from a truth batch lands in the trace at its own sample: true position,
// velocity, applied input, output disturbance, the miss flag, the measured position (for a position
// message that never came) and the answering control (u0, reference, mode, saturation, for a control
// message that never came). Each entry's values are distinct; none is a default.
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
  ASSERT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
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

// loop_timing_t's bins are variable-length arrays: lcm-gen's decoder resizes them to n_bins before it
// checks that the bytes hold them, so n_bins = -1 threw std::length_error out of the monitor's receive
// callback (the monitor died), and a large n_bins in a 200-byte message made it allocate n_bins * 16
// bytes. Such a message is now refused as not a timing report, and counted.
// Every field of a timing report reaches the monitor's LoopTimingStats: each a distinct value, none a
// default.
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
  const LoopTimingStats& t = b.timing()[0];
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
    EXPECT_NO_THROW(ok = ingest(b, channel::timing, bytes.data(), static_cast<int>(bytes.size()), nullptr)) << n;
    EXPECT_FALSE(ok) << n;
    EXPECT_EQ(b.counts().unknown, 1) << n;
    EXPECT_TRUE(b.timing().empty()) << n;
  }
}


// The log is closed before the monitor's summary work (a 10-minute soak's took 12.8 s, and a launch that
// killed the monitor during it lost the log's last buffered events: replay counted 74 events, the run 75).
// After close_log() every message handled before it is on disk, whatever happens to the process, and none
// after it is logged.
TEST(MonitorIngest, CloseLogPutsEveryMessageHandledSoFarOnDiskAndLogsNoMore) {
  const std::string path = (std::filesystem::temp_directory_path() / ("hddservo_ingest_" + std::to_string(::getpid()) + ".lcmlog")).string();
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

}  // namespace
}  // namespace hddservo::monitor
