// Writes the fuzz targets' seed corpus: valid message histories framed as tests/fuzz/fuzz_frames.hpp
// says, one folder per target, and the repository's scenarios for the loader.
//   fuzz_seeds OUT_DIR   (servo fuzz --seeds writes tests/fuzz/corpus with it)
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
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
    write(out / "plant_control", "wrong_sender", fuzz::frame(0, m) + tick + fuzz::frame(0, control(1, 0.1, 0)) + tick);
  }

  // Controller: references streamed ahead, positions a period apart, each answered.
  const std::string period = fuzz::raw_frame(2, std::string("\x01\x00", 2));
  const std::string answer = fuzz::raw_frame(3, "");
  {
    std::string s = fuzz::frame(1, reference(0, 63, 1000.0, false));
    for (int64_t k = 0; k < 10; ++k) s += fuzz::frame(0, position(k, 1000.0 + 0.01 * k)) + answer + period;
    write(out / "controller", "follow", s);
    std::string seeking;
    for (int64_t k = 0; k < 10; ++k)
      seeking += fuzz::frame(1, reference(k, k, 1000.0 + 2.0 * k, true)) + fuzz::frame(0, position(k, 1000.0 + 1.5 * k)) +
                 answer + period;
    write(out / "controller", "seek", seeking);
    write(out / "controller", "stall_backlog",
          fuzz::frame(1, reference(0, 200, 1000.0, false)) + fuzz::frame(0, position(0, 1000.0)) + answer +
              fuzz::raw_frame(2, std::string("\x40\x00", 2)) + fuzz::frame(0, position(1, 1000.0)) +
              fuzz::frame(0, position(2, 1000.0)) + fuzz::frame(0, position(60, 1000.0)) + answer);
  }

  // Refgen: a seek accepted and one refused (beyond the stroke), positions consuming the stream.
  {
    std::string s = fuzz::frame(0, seek(1, 5, 1200.0)) + fuzz::frame(0, seek(2, -1, 1e9));
    for (int64_t k = 0; k < 60; k += 3) s += fuzz::frame(1, position(k, 1000.0)) + fuzz::raw_frame(2, std::string("\x03\x00", 2));
    write(out / "refgen", "seek_and_follow", s);
    write(out / "refgen", "stall", fuzz::frame(1, position(0, 1000.0)) + fuzz::raw_frame(2, std::string("\x00\x01", 2)) +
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
  }

  // Scenario loader: the repository's scenarios.
  for (const auto& f : fs::directory_iterator(fs::path(HDD_SOURCE_DIR) / "config" / "scenarios"))
    if (f.path().extension() == ".yaml") {
      std::ifstream in(f.path(), std::ios::binary);
      write(out / "scenario", f.path().filename().string(), std::string(std::istreambuf_iterator<char>(in), {}));
    }
  std::cout << "seeds written to " << out.string() << "\n";
  return 0;
}
