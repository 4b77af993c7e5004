// The monitor's ingest (live and replay) against messages no honest sender makes: found by the fuzz
// target tests/fuzz/monitor_ingest_fuzz.cpp (README, "Fuzzing"), kept here as regression tests.
#include "transport/monitor_ingest.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <vector>

#include "transport/lcm_bus.hpp"

#include "hddservo/loop_timing_t.hpp"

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
