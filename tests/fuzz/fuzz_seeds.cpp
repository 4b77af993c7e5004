// Writes the fuzz targets' seed corpus: valid message histories framed as
// tests/fuzz/fuzz_frames.hpp says, one folder per target, and the repository's scenarios for the
// loader.
//   fuzz_seeds OUT_DIR   (servo fuzz --seeds writes tests/fuzz/corpus with it)
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "tests/fuzz/fuzz_frames.hpp"
#include "transport/translators.hpp"

using namespace hddservo;
namespace fs = std::filesystem;

namespace {

void write(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

hddservo::position_t position(int64_t k, double y, int32_t sender = kPlant) {
  MeasuredPosition s;
  s.seq = k;
  s.sender_id = sender;
  s.t_sample_ns = k * 200'000;
  s.t_sent_ns = s.t_sample_ns + 20'000;
  s.position = y;
  hddservo::position_t m{};
  transport::to_message(s, m);
  return m;
}

hddservo::control_t control(int64_t k, double u, int n_ahead) {
  ControlAnswer a;
  a.seq = k;
  a.sender_id = kController;
  a.out.n_u = 1;
  a.out.u[0] = u;
  a.out.n_ahead = n_ahead;
  for (int h = 0; h < n_ahead; ++h) a.out.u_ahead[h][0] = u * (h + 2);
  a.reference = 1000.0;
  hddservo::control_t m{};
  transport::to_message(a, m);
  return m;
}

hddservo::reference_t reference(int64_t k, int64_t last, double r, bool seeking) {
  ReferenceRun run;
  run.seq = k;
  run.last_seq = last;
  run.sender_id = kRefgen;
  run.ref.position = r;
  run.ref.target = seeking ? 1200.0 : r;
  run.ref.seeking = seeking;
  run.ref.seek_id = seeking ? 1 : 0;
  hddservo::reference_t m{};
  transport::to_message(run, m);
  return m;
}

hddservo::seek_command_t seek(int64_t id, int64_t start, double target) {
  SeekRequest s;
  s.id = id;
  s.sender_id = kLauncher;
  s.start_seq = start;
  s.target = target;
  hddservo::seek_command_t m{};
  transport::to_message(s, m);
  return m;
}

template <typename Msg>
std::string encoded(const Msg& m) {
  std::string b(static_cast<size_t>(m.getEncodedSize()), '\0');
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
// `bytes` with the big-endian integer of `width` bytes at `at` set to `value` (a hostile count).
std::string patched(std::string bytes, size_t at, int64_t value, int width) {
  for (int i = 0; i < width; ++i)
    bytes[at + static_cast<size_t>(i)] =
        static_cast<char>(static_cast<uint64_t>(value) >> (8 * (width - 1 - i)));
  return bytes;
}
// One LCM log event (lcm/eventlog.c, big-endian): sync word, event number, timestamp, channel
// length, data length, channel, data.
std::string log_event(int64_t number, const std::string& channel_name, const std::string& data) {
  std::string e(28, '\0');
  e = patched(e, 0, 0xEDA1DA01, 4);
  e = patched(e, 4, number, 8);
  e = patched(e, 12, 1000 * number, 8);
  e = patched(e, 20, static_cast<int64_t>(channel_name.size()), 4);
  e = patched(e, 24, static_cast<int64_t>(data.size()), 4);
  return e + channel_name + data;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds OUT_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  const std::string tick = fuzz::raw_frame(1, std::string(1, '\0'));

  // Plant: ticks answered by controls, with and without control-ahead; a missed control bridged by
  // predictions; a refused one (from the wrong sender).
  for (int n_ahead : {0, 8}) {
    std::string s;
    for (int64_t k = 0; k < 12; ++k) {
      if (k != 5) s += fuzz::frame(0, control(k, 0.01 * static_cast<double>(k % 3), n_ahead));
      s += tick;
    }
    write(out / "plant_control", "run_ahead" + std::to_string(n_ahead), s);
  }
  {
    hddservo::control_t m = control(0, 0.1, 2);
    m.sender_id = kRefgen;
    write(out / "plant_control", "wrong_sender",
          fuzz::frame(0, m) + tick + fuzz::frame(0, control(1, 0.1, 0)) + tick);
  }

  // Controller: references streamed ahead, positions a period apart, each answered.
  const std::string period = fuzz::raw_frame(2, std::string("\x01\x00", 2));
  const std::string answer = fuzz::raw_frame(3, "");
  {
    std::string s = fuzz::frame(1, reference(0, 63, 1000.0, false));
    for (int64_t k = 0; k < 10; ++k)
      s += fuzz::frame(0, position(k, 1000.0 + 0.01 * k)) + answer + period;
    write(out / "controller", "follow", s);
    std::string seeking;
    for (int64_t k = 0; k < 10; ++k)
      seeking += fuzz::frame(1, reference(k, k, 1000.0 + 2.0 * k, true)) +
                 fuzz::frame(0, position(k, 1000.0 + 1.5 * k)) + answer + period;
    write(out / "controller", "seek", seeking);
    write(out / "controller", "stall_backlog",
          fuzz::frame(1, reference(0, 200, 1000.0, false)) + fuzz::frame(0, position(0, 1000.0)) +
              answer + fuzz::raw_frame(2, std::string("\x40\x00", 2)) +
              fuzz::frame(0, position(1, 1000.0)) + fuzz::frame(0, position(2, 1000.0)) +
              fuzz::frame(0, position(60, 1000.0)) + answer);
  }

  // Refgen: a seek accepted and one refused (beyond the stroke), positions consuming the stream.
  {
    std::string s = fuzz::frame(0, seek(1, 5, 1200.0)) + fuzz::frame(0, seek(2, -1, 1e9));
    for (int64_t k = 0; k < 60; k += 3)
      s += fuzz::frame(1, position(k, 1000.0)) + fuzz::raw_frame(2, std::string("\x03\x00", 2));
    write(out / "refgen", "seek_and_follow", s);
    write(out / "refgen", "stall",
          fuzz::frame(1, position(0, 1000.0)) + fuzz::raw_frame(2, std::string("\x00\x01", 2)) +
              fuzz::frame(1, position(250, 1000.0)) + fuzz::frame(0, seek(3, 10, 1100.0)));
  }

  // Monitor ingest: one of each channel, as a short run's traffic.
  {
    std::string s;
    for (int64_t k = 0; k < 30; ++k) {
      s += fuzz::frame(0, position(k, 1000.0 + 0.01 * k));
      s += fuzz::frame(2, control(k, 0.01, 2));
      s += fuzz::frame(3, reference(k, k, 1000.0, false));
    }
    hddservo::plant_truth_t t{};
    t.seq = 0;
    t.sender_id = kPlant;
    t.n = 25;
    for (int i = 0; i < 25; ++i) t.true_position[i] = 1000.0 + 0.001 * i;
    s += fuzz::frame(1, t);
    hddservo::loop_timing_t timing{};
    timing.process = "plant";
    timing.sender_id = kPlant;
    timing.realtime = 1;
    timing.period_ns = 200'000;
    timing.cycles = 30;
    timing.bin_ns = 1000;
    timing.n_bins = 4;
    timing.wake_latency = {20, 8, 2, 0};
    timing.exec_time = {30, 0, 0, 0};
    s += fuzz::frame(4, timing);
    hddservo::event_t e{};
    e.seq = 3;
    e.sender_id = kRefgen;
    e.process = "refgen";
    e.kind = "seek_accepted";
    e.ref_id = 1;
    e.text = "seek 1 to 1200 track";
    s += fuzz::frame(5, e);
    write(out / "monitor_ingest", "short_run", s);

    // Hostile counts: what no honest sender makes, each once. control_t's n_ahead_values (int16 at
    // bytes the last two of its fixed part, control_fixed_bytes()) negative and huge;
    // loop_timing_t's n_bins (int32 after the process name "plant": byte 115) negative and huge; a
    // string length of 0 and -1 (event_t's and loop_timing_t's process length at byte 28).
    const std::string control_bytes = encoded(control(3, 0.01, 0));
    const std::string timing_bytes = encoded(timing), event_bytes = encoded(e);
    std::string hostile;
    for (int64_t n : {-1, -32768, 30000, 32767})
      hostile += fuzz::raw_frame(
          2,
          patched(control_bytes, static_cast<size_t>(transport::control_fixed_bytes() - 2), n, 2));
    for (int64_t n : {int64_t{-1}, int64_t{-2147483647} - 1, int64_t{1} << 30})
      hostile += fuzz::raw_frame(4, patched(timing_bytes, 115, n, 4));
    for (int64_t n : {0, -1}) {
      hostile += fuzz::raw_frame(5, patched(event_bytes, 28, n, 4));
      hostile += fuzz::raw_frame(4, patched(timing_bytes, 28, n, 4));
    }
    write(out / "monitor_ingest", "hostile_counts", s + hostile);

    // decode: one valid message of every type (kinds of tests/fuzz/decode_fuzz.cpp), then the
    // hostile ones.
    hddservo::pes_spectrum_t spectrum{};
    spectrum.n = 2;
    spectrum.frequency_hz = {10.0, 20.0};
    spectrum.asd = {1e-3, 2e-3};
    spectrum.cumulative_3sigma = {0.01, 0.02};
    spectrum.n_peaks = 1;
    spectrum.peak_hz = {20.0};
    spectrum.peak_3sigma = {0.02};
    const std::string spectrum_bytes = encoded(spectrum);
    constexpr size_t kSpectrumNAt = 8 + 8 + 4 + 8 + 4 + 8 + 8;
    std::string every =
        fuzz::frame(0, control(4, 0.02, 8)) + fuzz::frame(1, timing) + fuzz::frame(2, spectrum) +
        fuzz::frame(3, e) + fuzz::frame(4, position(4, 1000.0)) + fuzz::frame(5, t) +
        fuzz::frame(6, reference(4, 9, 1000.0, false)) + fuzz::frame(7, seek(1, 5, 1200.0));
    write(out / "decode", "every_type", every);
    std::string hostile_decode = fuzz::frame(0, control(4, 0.02, 8));
    for (int64_t n : {-1, -32768, 30000})
      hostile_decode += fuzz::raw_frame(
          0,
          patched(control_bytes, static_cast<size_t>(transport::control_fixed_bytes() - 2), n, 2));
    hostile_decode +=
        fuzz::frame(0, control(5, 0.02, 0));  // no predictions, into the message that held 8
    for (int64_t n : {int64_t{-1}, int64_t{1} << 30}) {
      hostile_decode += fuzz::raw_frame(1, patched(timing_bytes, 115, n, 4));
      hostile_decode += fuzz::raw_frame(2, patched(spectrum_bytes, kSpectrumNAt, n, 4));
    }
    hostile_decode += fuzz::raw_frame(
        2, patched(spectrum_bytes, kSpectrumNAt + 4 + 2 * 3 * 8, -1, 1));  // n_peaks
    for (int64_t n : {0, -1}) hostile_decode += fuzz::raw_frame(3, patched(event_bytes, 28, n, 4));
    write(out / "decode", "hostile_counts", hostile_decode);

    // replay_log: the short run as an LCM log; the same with a corrupt event in the middle (its
    // channel length, then its data length) and cut in its last event; and a log holding the
    // hostile messages.
    const char* const channels[] = {channel::position,  channel::truth,  channel::control,
                                    channel::reference, channel::timing, channel::event};
    std::string log;
    std::vector<size_t> starts;
    int64_t number = 0;
    fuzz::for_each_frame(
        reinterpret_cast<const uint8_t*>(s.data()), s.size(), [&](const fuzz::Frame& f) {
          starts.push_back(log.size());
          log += log_event(
              number++, channels[f.kind % 6],
              std::string(reinterpret_cast<const char*>(f.data), static_cast<size_t>(f.size)));
        });
    write(out / "replay_log", "short_run", log);
    const size_t middle = starts[starts.size() / 2];
    write(out / "replay_log", "corrupt_channel_length", patched(log, middle + 20, 5000, 4));
    write(out / "replay_log", "corrupt_data_length", patched(log, middle + 24, -1, 4));
    write(out / "replay_log", "cut_in_last_event", log.substr(0, starts.back() + 30));
    std::string hostile_log;
    fuzz::for_each_frame(
        reinterpret_cast<const uint8_t*>(hostile.data()), hostile.size(),
        [&](const fuzz::Frame& f) {
          hostile_log += log_event(
              number++, channels[f.kind % 6],
              std::string(reinterpret_cast<const char*>(f.data), static_cast<size_t>(f.size)));
        });
    write(out / "replay_log", "hostile_counts", log + hostile_log);
  }

  // Scenario loader: the repository's scenarios.
  for (const auto& f : fs::directory_iterator(fs::path(HDD_SOURCE_DIR) / "config" / "scenarios"))
    if (f.path().extension() == ".yaml") {
      std::ifstream in(f.path(), std::ios::binary);
      write(out / "scenario", f.path().filename().string(),
            std::string(std::istreambuf_iterator<char>(in), {}));
    }
  std::cout << "seeds written to " << out.string() << "\n";
  return 0;
}
