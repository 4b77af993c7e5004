#include "scenario/scenario.hpp"

#include <gmock/gmock.h>
#include "tests/common/fifo_release.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>

#include "scenario/run.hpp"

namespace hddservo::scenario {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

// Writes a scenario next to the real ones (so relative plant/controller paths resolve) and removes
// it.
struct TempScenario {
  std::string path;
  explicit TempScenario(const std::string& text, const std::string& name = "tmp_test") {
    path = std::string(HDD_SOURCE_DIR) + "/config/scenarios/." + name + "_" +
           std::to_string(::getpid()) + ".yaml";
    std::ofstream(path) << text;
  }
  ~TempScenario() { fs::remove(path); }
};

std::string base_text() {
  return "plant: ../plants/skeleton_double_integrator.yaml\n"
         "controller: ../controllers/pd_lead_skeleton.yaml\n"
         "refgen: { profile: min_jerk, max_acceleration: 5.0e7, acceleration_constant: 3.7449e9 }\n"
         "disturbances: { sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4 }\n"
         "duration_s: 0.2\n";
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Scenario, DemoLoads) {
  const ScenarioSpec s = load_scenario(kDemo);
  EXPECT_EQ(s.name, "demo");
  EXPECT_DOUBLE_EQ(s.sample_time_s, 2e-4);
  ASSERT_EQ(s.seeks.size(), 2u);
  EXPECT_EQ(s.seeks[0].start_seq, 2500);  // 0.5 s at 5 kHz
  EXPECT_EQ(s.samples(), 50000);
}

TEST(Scenario, SameSeedSameNumbersBitForBit) {
  Overrides o;
  o.duration_s = 1.0;
  const SimResult a = simulate(load_scenario(kDemo, o));
  const SimResult b = simulate(load_scenario(kDemo, o));
  EXPECT_EQ(a.trace.measured, b.trace.measured);  // exact equality of doubles
  EXPECT_EQ(a.trace.u, b.trace.u);
  EXPECT_EQ(a.summary.as_json()["digest"], b.summary.as_json()["digest"]);
  o.seed = 8;
  const SimResult c = simulate(load_scenario(kDemo, o));
  EXPECT_NE(a.summary.as_json()["digest"], c.summary.as_json()["digest"])
      << "another seed must change the noise";
}

TEST(Scenario, DemoSeeksSettleWithFeedforward) {
  const SimResult r = simulate(load_scenario(kDemo));
  ASSERT_EQ(r.summary.as_json()["seeks"].size(), 2u);
  for (const auto& s : nlohmann::json(r.summary.as_json()["seeks"])) {
    EXPECT_TRUE(s["settled"].get<bool>());
    // A 200-track min-jerk profile lasts 4.8 ms; with the velocity-exact feed-forward the head is
    // within the 0.3-track band by the profile's end plus a few samples.
    EXPECT_LT(s["settling_time_s"].get<double>(), 0.0060);
    EXPECT_LT(s["overshoot"].get<double>(), 0.3);
  }
  EXPECT_TRUE(r.summary.as_json()["passed"].get<bool>()) << r.summary.as_json()["failures"].dump();
}

TEST(Scenario, SeekBeyondTheLastTrackIsRefused) {
  TempScenario t(base_text() + "seeks:\n  - { at_s: 0.05, target: 250000 }\n");
  const std::string msg = error_of([&] { load_scenario(t.path); });
  EXPECT_THAT(msg, HasSubstr(t.path + ":7: seeks[0].target: seek beyond the plant's stroke"));
  EXPECT_THAT(msg, HasSubstr("expected a target in [0, 100000]"));
}

// The stroke [0, last_track] at its edges: -1, just below 0, 0, the last track, just past it, NaN,
// +-inf.
TEST(Scenario, CheckSeekTargetAtTheEdgesOfTheStroke) {
  plant::PlantInfo info;
  info.name = "edge";
  info.output_unit = "track";
  info.last_track = 100000.0;
  EXPECT_EQ(refgen::check_seek_target(info, 0.0), "");
  EXPECT_EQ(refgen::check_seek_target(info, 100000.0), "");
  EXPECT_EQ(refgen::check_seek_target(info, 50000.5), "");
  EXPECT_THAT(refgen::check_seek_target(info, -1.0),
              HasSubstr("target -1 track is outside the stroke [0, 100000] of plant edge"));
  EXPECT_THAT(refgen::check_seek_target(info, -1e-300), HasSubstr("outside the stroke"));
  EXPECT_THAT(refgen::check_seek_target(info, 100001.0),
              HasSubstr("target 100001 track is outside the stroke"));
  EXPECT_THAT(refgen::check_seek_target(info, std::nextafter(100000.0, 1e6)),
              HasSubstr("outside the stroke"));
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()})
    EXPECT_EQ(refgen::check_seek_target(info, bad), "the target is not a finite number") << bad;
}

TEST(Scenario, SeekTargetsAndInitialPositionAtTheEdgesOfTheStroke) {
  // The skeleton plant's last_track is 100000.
  auto load_with = [](const std::string& extra) {
    TempScenario t(base_text() + extra);
    return std::make_pair(t.path, error_of([&] { load_scenario(t.path); }));
  };
  for (const char* ok : {"0", "100000", "99999.999"}) {
    EXPECT_EQ(load_with(std::string("seeks:\n  - { at_s: 0.05, target: ") + ok + " }\n").second,
              "(no error)")
        << ok;
    EXPECT_EQ(load_with(std::string("initial_position: ") + ok + "\n").second, "(no error)") << ok;
  }
  for (const char* bad : {"-1", "-0.001", "100000.001", "100001"}) {
    const auto [path, msg] =
        load_with(std::string("seeks:\n  - { at_s: 0.05, target: ") + bad + " }\n");
    EXPECT_THAT(msg, HasSubstr(path + ":7: seeks[0].target: seek beyond the plant's stroke"))
        << bad;
    EXPECT_THAT(msg, HasSubstr(std::string("got ") + bad)) << bad;
    const auto [ipath, imsg] = load_with(std::string("initial_position: ") + bad + "\n");
    EXPECT_THAT(imsg, HasSubstr(ipath + ":6: initial_position: expected a position in [0, 100000]"))
        << bad;
  }
  for (const char* bad : {".nan", ".inf", "-.inf"}) {
    const auto [path, msg] =
        load_with(std::string("seeks:\n  - { at_s: 0.05, target: ") + bad + " }\n");
    EXPECT_THAT(msg,
                HasSubstr(path + ":7: seeks[0].target: expected a number, got \"" + bad + "\""))
        << bad;
    const auto [ipath, imsg] = load_with(std::string("initial_position: ") + bad + "\n");
    EXPECT_THAT(imsg,
                HasSubstr(ipath + ":6: initial_position: expected a number, got \"" + bad + "\""))
        << bad;
  }
}

// yaml-cpp would keep one of two duration_s silently; the loader names the file, both lines and the
// key.
TEST(Scenario, KeyGivenTwiceIsRefusedWithBothLines) {
  TempScenario t(base_text() + "settle_band: 0.2\nduration_s: 0.3\n");
  EXPECT_EQ(error_of([&] { load_scenario(t.path); }),
            t.path +
                ":7: duration_s: the key 'duration_s' is given twice in one mapping, at lines 5 "
                "and 7; expected each key once");
  TempScenario nested(base_text() + "seeks:\n  - { at_s: 0.05, target: 10, target: 20 }\n");
  EXPECT_EQ(error_of([&] { load_scenario(nested.path); }),
            nested.path +
                ":7: seeks[0].target: the key 'target' is given twice in one mapping, at lines 7 "
                "and 7; expected each key once");
  TempScenario rt(base_text() +
                  "realtime:\n  plant: { cpu: 1 }\n  spin_us: 3\n  plant: { cpu: 0 }\n");
  EXPECT_EQ(error_of([&] { load_scenario(rt.path); }),
            rt.path +
                ":9: realtime.plant: the key 'plant' is given twice in one mapping, at lines 7 and "
                "9; expected each key once");
}

// description is text for people: a string (any scalar), read back as written; a list or a mapping
// is refused at its line.
TEST(Scenario, DescriptionMustBeAString) {
  TempScenario ok(base_text() + "description: a short seek on the skeleton plant\n");
  EXPECT_EQ(load_scenario(ok.path).description, "a short seek on the skeleton plant");
  TempScenario map(base_text() + "description: { a: 1 }\n");
  EXPECT_EQ(error_of([&] { load_scenario(map.path); }),
            map.path + ":6: description: expected a string, got a mapping");
  TempScenario list(base_text() + "description: [one, two]\n");
  EXPECT_EQ(error_of([&] { load_scenario(list.path); }),
            list.path + ":6: description: expected a string, got a list");
  TempScenario block(base_text() + "description:\n  - one\n");
  EXPECT_EQ(error_of([&] { load_scenario(block.path); }),
            block.path + ":7: description: expected a string, got a list");
}

std::string seeks_text(int n, const std::string& tail = "") {
  std::string t = "seeks:\n";
  for (int i = 0; i < n; ++i)
    t += "  - { at_s: " + std::to_string(0.001 * (i + 1)) +
         ", target: " + std::to_string(100 * (i + 1)) + " }\n";
  return t + tail;
}

// At most 63 seeks (kMaxSeeks): 63 load and are read back; the 64th is refused at its line (line 6
// holds "seeks:", entry i is on line 7 + i), while scanning: the malformed text after it is never
// reached.
TEST(Scenario, SeekListOnAndPastItsMaximum) {
  TempScenario on(base_text() + seeks_text(63));
  const ScenarioSpec s = load_scenario(on.path);
  ASSERT_EQ(s.seeks.size(), 63u);
  for (size_t i = 0; i < s.seeks.size(); ++i) {
    EXPECT_EQ(s.seeks[i].start_seq, std::llround(0.001 * static_cast<double>(i + 1) / 2e-4)) << i;
    EXPECT_EQ(s.seeks[i].target, 100.0 * static_cast<double>(i + 1)) << i;
  }
  const std::string over =
      ":70: seeks[63]: more than 63 entries; expected at most 63 seeks per scenario (the reference "
      "generator's pool)";
  TempScenario past(base_text() + seeks_text(64));
  EXPECT_EQ(error_of([&] { load_scenario(past.path); }), past.path + over);
  TempScenario broken(base_text() + seeks_text(100, "  - { at_s: [\n"));
  EXPECT_EQ(error_of([&] { load_scenario(broken.path); }), broken.path + over);
}

// A scenario of more than 1 MiB (kMaxConfigFileBytes) is refused with its size and the limit,
// before it is read.
TEST(Scenario, OversizedScenarioIsRefusedBeforeItIsRead) {
  std::string text = base_text() + "#";
  text += std::string((size_t{1} << 20) + 1 - text.size() - 1, 'x') + "\n";
  TempScenario big(text);
  ASSERT_EQ(fs::file_size(big.path), (size_t{1} << 20) + 1);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(
      error_of([&] { load_scenario(big.path); }),
      big.path + ": 1048577 bytes, too large: the limit of a configuration file is 1048576 bytes");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.5);
}

TEST(Scenario, MissingOrDirectoryScenarioNamesThePath) {
  const std::string missing =
      std::string(HDD_SOURCE_DIR) + "/config/scenarios/no_such_scenario.yaml";
  EXPECT_EQ(error_of([&] { load_scenario(missing); }),
            missing + ": cannot open the file (No such file or directory)");
  const std::string dir = std::string(HDD_SOURCE_DIR) + "/config/scenarios";
  EXPECT_EQ(error_of([&] { load_scenario(dir); }),
            dir + ": a directory, expected a regular YAML file");
}

// Exit status and stderr of a command.
std::pair<int, std::string> run_command(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// Every tool that takes a scenario refuses a missing one, or a directory, with its path and exit 2
// (a config error), as it refuses a bad key; none starts a process first.
TEST(Scenario, ToolsExitTwoNamingAMissingScenario) {
  const std::string missing = std::string(HDD_BINARY_DIR) + "/no_such_scenario.yaml";
  const std::string dir = std::string(HDD_SOURCE_DIR) + "/config";
  int tried = 0;
  for (const char* tool : {"tools/hddservo_sim", "tools/hddservo_loop", "tools/hddservo_launch"}) {
    const std::string bin = std::string(HDD_BINARY_DIR) + "/" + tool;
    if (!fs::exists(bin))
      continue;  // not built in this tree: the tools are built with `servo test`
    ++tried;
    const auto [status, text] =
        run_command(bin + " " + missing + " --out " + HDD_BINARY_DIR + "/missing_scenario_out");
    EXPECT_EQ(status, 2) << tool << ": " << text;
    EXPECT_THAT(text, HasSubstr(missing + ": cannot open the file (No such file or directory)"))
        << tool;
    const auto [dstatus, dtext] =
        run_command(bin + " " + dir + " --out " + HDD_BINARY_DIR + "/missing_scenario_out");
    EXPECT_EQ(dstatus, 2) << tool << ": " << dtext;
    EXPECT_THAT(dtext, HasSubstr(dir + ": a directory, expected a regular YAML file")) << tool;
  }
  // The script behind `servo stress` refuses it before any load, baseline or run.
  const std::string src = HDD_SOURCE_DIR;
  for (const std::string& script :
       {src + "/tools/stress " + HDD_BINARY_DIR + " --no-load --scenario " + missing}) {
    const auto start = std::chrono::steady_clock::now();
    const auto [status, text] = run_command(script);
    EXPECT_EQ(status, 2) << script << ": " << text;
    EXPECT_THAT(text, HasSubstr(missing)) << script;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0)
        << script;
  }
  if (tried == 0) GTEST_SKIP() << "no tool built under " << HDD_BINARY_DIR << "/tools";
}

// Each scenario key's range (scenario/scenario.cpp, common/config.hpp Range): a value on each limit
// and one just inside are loaded and read back from the struct; one just outside is refused with
// the file, the line, the key path and the range. Open bounds (duration_s > 0, settle_band > 0 ...)
// refuse the limit.
struct KeyCase {
  std::string key_path;  // as the error names it
  std::string yaml;      // the line, with {} for the value
  std::vector<std::string> accepted;
  std::vector<std::string> refused;
  std::string expected;  // the range as the error states it
  std::function<double(const ScenarioSpec&)> read_back;
};

std::string with_value(std::string line, const std::string& v) {
  return line.replace(line.find("{}"), 2, v);
}

TEST(ScenarioKeyRanges, OnInsideAndOutsideEachLimitAndReadBack) {
  const std::string head =
      "plant: ../plants/skeleton_double_integrator.yaml\n"
      "controller: ../controllers/pd_lead_skeleton.yaml\n"
      "refgen: { profile: step }\n";  // lines 1-3; the key under test on line 4
  const std::string dur = "duration_s: 0.2\n";
  const std::vector<KeyCase> cases = {
      {"duration_s",
       "duration_s: {}\n",
       {"3600", "3599.999", "0.0002", "1e-300"},
       {"0", "-0.001", "3600.001"},
       "a number in (0, 3600]",
       [](const ScenarioSpec& s) { return s.duration_s; }},
      {"settle_band",
       "settle_band: {}\n" + dur,
       {"1e-300", "0.3"},
       {"0", "-1e-300"},
       "a number > 0",
       [](const ScenarioSpec& s) { return s.settle_band; }},
      {"settle_window_s",
       "settle_window_s: {}\n" + dur,
       {"1e-300", "0.05"},
       {"0", "-0.001"},
       "a number > 0",
       [](const ScenarioSpec& s) { return s.settle_window_s; }},
      {"seed",
       "seed: {}\n" + dur,
       {"0", "1", "9223372036854775807"},
       {"-1"},
       "a whole number in [0, 9223372036854775807]",
       [](const ScenarioSpec& s) { return static_cast<double>(s.seed); }},
      {"criteria.settle_time_max_s",
       "criteria: { settle_time_max_s: {} }\n" + dur,
       {"1e-300", "0.02"},
       {"0"},
       "a number > 0",
       [](const ScenarioSpec& s) { return s.criteria.settle_time_max_s.value(); }},
      {"criteria.pes_3sigma_max",
       "criteria: { pes_3sigma_max: {} }\n" + dur,
       {"1e-300", "0.25"},
       {"0", "-0.25"},
       "a number > 0",
       [](const ScenarioSpec& s) { return s.criteria.pes_3sigma_max.value(); }},
      {"criteria.deadline_misses_max",
       "criteria: { deadline_misses_max: {} }\n" + dur,
       {"0", "1", "100"},
       {"-1"},
       "a whole number in [0, 9223372036854775807]",
       [](const ScenarioSpec& s) {
         return static_cast<double>(s.criteria.deadline_misses_max.value());
       }},
      {"realtime.time_scale",
       "realtime: { time_scale: {} }\n" + dur,
       {"1", "1.000001", "999.999", "1000"},
       {"0.999999", "1000.001"},
       "a number in [1, 1000]",
       [](const ScenarioSpec& s) { return s.realtime.time_scale; }},
      {"realtime.lead_samples",
       "realtime: { lead_samples: {} }\n" + dur,
       {"1", "2", "4095", "4096"},
       {"0", "4097"},
       "a whole number in [1, 4096]",
       [](const ScenarioSpec& s) { return static_cast<double>(s.realtime.lead_samples); }},
      {"realtime.spin_us",
       "realtime: { spin_us: {} }\n" + dur,
       {"0", "0.001", "1000"},
       {"-0.001", "1000.001"},
       "a number in [0, 1000]",
       [](const ScenarioSpec& s) { return s.realtime.spin_us; }},
      {"realtime.early_wake_us",
       "realtime: { early_wake_us: {} }\n" + dur,
       {"0", "999.999", "1000"},
       {"-0.001", "1000.001"},
       "a number in [0, 1000]",
       [](const ScenarioSpec& s) { return s.realtime.early_wake_us; }},
      {"realtime.controller_wake_us",
       "realtime: { controller_wake_us: {} }\n" + dur,
       {"-1000", "-999.999", "0", "1000"},
       {"-1000.001", "1000.001"},
       "a number in [-1000, 1000]",
       [](const ScenarioSpec& s) { return s.realtime.controller_wake_us.value(); }},
      {"realtime.plant.priority",
       "realtime: { plant: { priority: {} } }\n" + dur,
       {"0", "1", "98"},
       {"-1", "99"},
       "a whole number in [0, 98]",
       [](const ScenarioSpec& s) { return static_cast<double>(s.realtime.plant.priority); }},
      {"realtime.relay.cpu",
       "realtime: { relay: { cpu: {} } }\n" + dur,
       {"-1", "0", "1023"},
       {"-2", "1024"},
       "a whole number in [-1, 1023]",
       [](const ScenarioSpec& s) { return static_cast<double>(s.realtime.relay.cpu); }},
      {"seeks[0].at_s",
       "seeks: [ { at_s: {}, target: 10 } ]\n" + dur,
       {"0", "0.1998"},
       {"-0.001", "0.2001"},
       "a number in [0, 0.2]",
       [](const ScenarioSpec& s) {
         return static_cast<double>(s.seeks.at(0).start_seq) * s.sample_time_s;
       }},
  };
  for (const KeyCase& k : cases) {
    for (const std::string& v : k.accepted) {
      TempScenario t(head + with_value(k.yaml, v), "range");
      std::optional<ScenarioSpec> spec;
      const std::string msg = error_of([&] { spec.emplace(load_scenario(t.path)); });
      ASSERT_EQ(msg, "(no error)") << k.key_path << " = " << v;
      const double want = std::stod(v);
      if (k.key_path == "seeks[0].at_s")  // at_s is kept in samples: the nearest sample time
        EXPECT_NEAR(k.read_back(*spec), want, spec->sample_time_s / 2) << k.key_path << " = " << v;
      else
        EXPECT_EQ(k.read_back(*spec), want) << k.key_path << " = " << v;
    }
    for (const std::string& v : k.refused) {
      TempScenario t(head + with_value(k.yaml, v), "range");
      EXPECT_EQ(error_of([&] { load_scenario(t.path); }),
                t.path + ":4: " + k.key_path + ": expected " + k.expected + ", got " + v)
          << k.key_path << " = " << v;
    }
  }
}

TEST(Scenario, MisspeltKeyIsRefused) {
  TempScenario t(base_text() + "sedd: 3\n");
  EXPECT_THAT(error_of([&] { load_scenario(t.path); }), HasSubstr("sedd: unknown key"));
}

// The wake-up keys (README, "Wake-up strategy"): read as given, defaults when absent, and a value
// out of range names the file, the line and the key.
TEST(Scenario, WakeUpKeysAreReadAndCheckedAtTheirLine) {
  {
    const ScenarioSpec d = load_scenario(kDemo);
    EXPECT_EQ(d.realtime.early_wake_us, 0.0);
    EXPECT_FALSE(d.realtime.controller_wake_us.has_value()) << "a futex wake unless asked";
    EXPECT_FALSE(d.realtime.reserve_plant_cpu);
  }
  {
    TempScenario t(
        base_text() +
        "realtime: { early_wake_us: 12.5, controller_wake_us: -4, reserve_plant_cpu: true }\n");
    const ScenarioSpec s = load_scenario(t.path);
    EXPECT_EQ(s.realtime.early_wake_us, 12.5);
    ASSERT_TRUE(s.realtime.controller_wake_us.has_value());
    EXPECT_EQ(*s.realtime.controller_wake_us, -4.0);
    EXPECT_TRUE(s.realtime.reserve_plant_cpu);
    Overrides o;
    o.early_wake_us = 3.0;
    EXPECT_EQ(load_scenario(t.path, o).realtime.early_wake_us, 3.0) << "--early-wake-us wins";
    o.early_wake_us = -1.0;
    EXPECT_THAT(
        error_of([&] { load_scenario(t.path, o); }),
        HasSubstr(
            t.path +
            ": --early-wake-us: realtime.early_wake_us: expected a number in [0, 1000], got -1"));
  }
  {
    TempScenario t(base_text() + "realtime:\n  early_wake_us: -1\n");
    EXPECT_THAT(error_of([&] { load_scenario(t.path); }),
                HasSubstr(t.path + ":7: realtime.early_wake_us"));
  }
  {
    TempScenario t(base_text() + "realtime:\n  reserve_plant_cpu: 3\n");
    EXPECT_THAT(error_of([&] { load_scenario(t.path); }),
                HasSubstr(":7: realtime.reserve_plant_cpu"));
  }
  // realtime.plant_clock: sleep unless asked; spin only on a reserved, configured CPU and with no
  // early wake, from the file or --early-wake-us; each refusal names the file, the line and the
  // key.
  {
    EXPECT_EQ(load_scenario(kDemo).realtime.plant_clock, PlantClock::sleep);
    EXPECT_EQ(load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml")
                  .realtime.plant_clock,
              PlantClock::spin);
    TempScenario ok(base_text() + "realtime:\n  plant_clock: spin\n  reserve_plant_cpu: true\n");
    EXPECT_EQ(load_scenario(ok.path).realtime.plant_clock, PlantClock::spin);
    Overrides o;
    o.early_wake_us = 10.0;
    EXPECT_THAT(error_of([&] { load_scenario(ok.path, o); }),
                HasSubstr(ok.path + ":7: realtime.plant_clock: spin polls the clock the whole "
                                    "period, so early_wake_us must be 0"));
    TempScenario unreserved(base_text() + "realtime:\n  plant_clock: spin\n");
    EXPECT_THAT(
        error_of([&] { load_scenario(unreserved.path); }),
        HasSubstr(unreserved.path +
                  ":7: realtime.plant_clock: spin needs reserve_plant_cpu: true and a plant.cpu"));
    TempScenario anywhere(base_text() +
                          "realtime:\n  plant_clock: spin\n  reserve_plant_cpu: true\n  plant: { "
                          "priority: 80, cpu: -1 }\n");
    EXPECT_THAT(error_of([&] { load_scenario(anywhere.path); }),
                HasSubstr("needs reserve_plant_cpu: true and a plant.cpu"));
    TempScenario woken(
        base_text() +
        "realtime:\n  plant_clock: spin\n  reserve_plant_cpu: true\n  early_wake_us: 10\n");
    EXPECT_THAT(error_of([&] { load_scenario(woken.path); }),
                HasSubstr("early_wake_us must be 0 (got 10"));
    TempScenario misspelt(base_text() + "realtime:\n  plant_clock: spinning\n");
    EXPECT_THAT(error_of([&] { load_scenario(misspelt.path); }),
                HasSubstr(":7: realtime.plant_clock"));
  }
  // realtime.shield: off unless asked for (the 26.4 kHz scenarios ask for it in their shared
  // block); asked for without a reserved and configured plant CPU, refused at its line; --shield /
  // --no-shield (Overrides::shield) over the file's.
  {
    EXPECT_FALSE(load_scenario(kDemo).realtime.shield) << "the demo skeleton reserves no CPU";
    const std::string ieej = std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml";
    EXPECT_TRUE(load_scenario(ieej).realtime.shield)
        << "config/realtime/ieej_26k4.yaml asks for it";
    Overrides off;
    off.shield = false;
    EXPECT_FALSE(load_scenario(ieej, off).realtime.shield);
    Overrides on;
    on.shield = true;
    EXPECT_TRUE(load_scenario(ieej, on).realtime.shield);
    TempScenario reserved(base_text() + "realtime:\n  reserve_plant_cpu: true\n");
    EXPECT_FALSE(load_scenario(reserved.path).realtime.shield);
    TempScenario asked(base_text() + "realtime:\n  reserve_plant_cpu: true\n  shield: true\n");
    EXPECT_TRUE(load_scenario(asked.path).realtime.shield);
    EXPECT_FALSE(load_scenario(asked.path, off).realtime.shield);
    EXPECT_THAT(
        error_of([&] { load_scenario(kDemo, on); }),
        HasSubstr(
            std::string(kDemo) +
            ": --shield: realtime.shield: true needs reserve_plant_cpu: true and a plant.cpu"));
    TempScenario unreserved(base_text() + "realtime:\n  shield: true\n");
    EXPECT_THAT(
        error_of([&] { load_scenario(unreserved.path); }),
        HasSubstr(unreserved.path +
                  ":7: realtime.shield: true needs reserve_plant_cpu: true and a plant.cpu"));
    TempScenario anywhere(base_text() +
                          "realtime:\n  reserve_plant_cpu: true\n  shield: true\n  plant: { "
                          "priority: 80, cpu: -1 }\n");
    EXPECT_THAT(error_of([&] { load_scenario(anywhere.path); }),
                HasSubstr("realtime.shield: true needs reserve_plant_cpu"));
    TempScenario misspelt(base_text() + "realtime:\n  shield: yes please\n");
    EXPECT_THAT(error_of([&] { load_scenario(misspelt.path); }), HasSubstr(":7: realtime.shield"));
  }
  // The monitor's intake thread: SCHED_FIFO 1 on the monitor's CPUs unless placed; placed, as
  // given.
  {
    const ScenarioSpec d = load_scenario(kDemo);
    EXPECT_EQ(d.realtime.intake.priority, 1);
    EXPECT_EQ(d.realtime.intake.cpu, -1);
    TempScenario t(base_text() + "realtime:\n  intake: { priority: 2, cpu: 1 }\n");
    const ScenarioSpec s = load_scenario(t.path);
    EXPECT_EQ(s.realtime.intake.priority, 2);
    EXPECT_EQ(s.realtime.intake.cpu, 1);
    TempScenario bad(base_text() + "realtime:\n  intake: { priority: 2, cpux: 1 }\n");
    EXPECT_THAT(error_of([&] { load_scenario(bad.path); }),
                HasSubstr(":7: realtime.intake.cpux: unknown key"));
  }
  // Every 26.4 kHz scenario runs at its real rate, with the measured placement.
  for (const char* name :
       {"ieej_follow", "ieej_v2_follow", "fssmc_follow", "shim_seek_ieej", "shim_seek"}) {
    const ScenarioSpec s =
        load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
    EXPECT_EQ(s.realtime.time_scale, 1.0) << name;
    EXPECT_NEAR(1.0 / s.sample_time_s, 26400.0, 1e-6) << name;
    EXPECT_EQ(s.realtime.controller.cpu, s.realtime.plant.cpu) << name;
    EXPECT_GT(s.realtime.controller.priority, s.realtime.plant.priority) << name;
    EXPECT_TRUE(s.realtime.reserve_plant_cpu) << name;
  }
}

TEST(Scenario, MissingPlantFileIsNamed) {
  TempScenario t(
      "plant: ../plants/nope.yaml\ncontroller: ../controllers/pd_lead_skeleton.yaml\nrefgen: { "
      "profile: step }\nduration_s: 1\n");
  const std::string msg = error_of([&] { load_scenario(t.path); });
  EXPECT_THAT(msg, HasSubstr("plant: cannot load the file it names"));
  EXPECT_THAT(msg, HasSubstr("nope.yaml: cannot open the file"));
}

TEST(Scenario, BadLawParameterFailsAtBuildWithTheControllerFile) {
  TempScenario t(
      "plant: ../plants/skeleton_double_integrator.yaml\ncontroller: { law: pd_lead, kp: -1, kd: 0 "
      "}\n"
      "refgen: { profile: step }\nduration_s: 1\n");
  const ScenarioSpec s = load_scenario(t.path);
  EXPECT_THAT(error_of([&] { build_parts(s); }),
              HasSubstr("controller.kp: expected a number >= 0, got -1"));
}

// Every error names the line of the key in the file that holds it, at each level of inclusion: the
// scenario itself, the plant, controller and refgen files it names (relative paths), an inline
// plant section, and a plant file under plant_overrides. (A YAML::Clone of the plant section would
// make every plant error line 1.)
class IncludedFileLines : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hdd_lines_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "plants");
    fs::create_directories(dir_ / "scenarios");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& rel, const std::string& text) {
    const fs::path p = dir_ / rel;
    std::ofstream(p) << text;
    return p.string();
  }
  // The skeleton plant with `line6` as its sixth line (sample_time_s there in the real file).
  std::string plant(const std::string& line6, const std::string& extra = "") {
    return write("plants/p.yaml",
                 "# a plant\nmodel: double_integrator\nname: p\n\n# the period:\n" + line6 +
                     "\nkv: 951.2\nky: 3.937e6\ninput_limit: 0.5\nlast_track: 100000\n" + extra);
  }
  std::string scenario(const std::string& plant_entry, const std::string& extra = "") {
    return write("scenarios/s.yaml", "name: s\nplant: " + plant_entry + "\ncontroller: " + kSrc +
                                         "/config/controllers/pd_lead_skeleton.yaml\n"
                                         "refgen: { profile: min_jerk, max_acceleration: 5.0e7, "
                                         "acceleration_constant: 3.7449e9 }\nduration_s: 0.2\n" +
                                         extra);
  }
  const std::string kSrc = HDD_SOURCE_DIR;
  fs::path dir_;
};

TEST_F(IncludedFileLines, KeyInTheScenarioItself) {
  plant("sample_time_s: 2.0e-4");
  const std::string s = scenario("../plants/p.yaml", "\nsettle_band: -3\n");  // line 7
  EXPECT_THAT(error_of([&] { load_scenario(s); }),
              HasSubstr(s + ":7: settle_band: expected a number > 0, got -3"));
}

TEST_F(IncludedFileLines, KeyInAnIncludedPlantFileAtLoad) {
  const std::string p = plant("sample_time_s: 5.0");
  const std::string s = scenario("../plants/p.yaml");
  const std::string msg = error_of([&] { load_scenario(s); });
  EXPECT_THAT(msg, HasSubstr(fs::path(p).lexically_normal().string() +
                             ":6: sample_time_s: expected a number in"))
      << msg;
}

TEST_F(IncludedFileLines, KeyInAnIncludedPlantFileAtBuild) {
  // Line 12: the sixth line is fine, the error is further down.
  const std::string p = plant("sample_time_s: 2.0e-4", "\ninput_delay_s: 7\n");
  const std::string s = scenario("../plants/p.yaml");
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(fs::path(p).lexically_normal().string() +
                             ":12: input_delay_s: expected a number in [0, "))
      << msg;
}

TEST_F(IncludedFileLines, KeyInAnIncludedControllerFile) {
  plant("sample_time_s: 2.0e-4");
  const std::string c = write("c.yaml", "law: pd_lead\n\nkp: 1\n# derivative\nkd: -2\n");
  const std::string s = scenario("../plants/p.yaml");
  std::string text = std::string(std::istreambuf_iterator<char>(std::ifstream(s).rdbuf()), {});
  const std::string from = kSrc + "/config/controllers/pd_lead_skeleton.yaml";
  text.replace(text.find(from), from.size(), "../c.yaml");
  write("scenarios/s.yaml", text);
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(fs::path(c).lexically_normal().string() +
                             ":5: kd: expected a number >= 0, got -2"))
      << msg;
}

TEST_F(IncludedFileLines, KeyInAnInlinePlantSection) {
  const std::string s =
      write("scenarios/s.yaml",
            "name: s\nplant:\n  model: double_integrator\n  sample_time_s: 2.0e-4\n  kv: 951.2\n"
            "  ky: -1\ncontroller: " +
                kSrc +
                "/config/controllers/pd_lead_skeleton.yaml\n"
                "refgen: { profile: step }\nduration_s: 0.2\n");
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(s + ":6: plant.ky: expected a number > 0, got -1")) << msg;
}

TEST_F(IncludedFileLines, KeyInAPlantFileUnderPlantOverrides) {
  const std::string p = plant("sample_time_s: 2.0e-4", "\ninput_delay_s: 7\n");
  const std::string s = scenario("../plants/p.yaml", "plant_overrides: { input_limit: 0.4 }\n");
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(fs::path(p).lexically_normal().string() +
                             ":12: input_delay_s: expected a number in [0, "))
      << msg;
}

// A key under plant_overrides is the scenario's: its error names the scenario file, its line there
// and plant_overrides.KEY, not the plant file's name; the plant's own keys keep the plant file and
// line.
TEST_F(IncludedFileLines, KeyUnderPlantOverridesNamesTheScenarioFile) {
  const std::string p = plant("sample_time_s: 2.0e-4");
  {
    const std::string s =
        scenario("../plants/p.yaml", "plant_overrides:\n  input_limit: 0.4\n  bogus_key: 1\n");
    const ScenarioSpec spec = load_scenario(s);
    EXPECT_EQ(spec.plant_config.number("input_limit", Range{}), 0.4) << "the override's value";
    const std::string msg = error_of([&] { build_parts(spec); });
    EXPECT_THAT(msg, HasSubstr(s + ":8: plant_overrides.bogus_key: unknown key; expected one of: "))
        << msg;
  }
  {
    const std::string s = scenario("../plants/p.yaml", "plant_overrides:\n  ky: -2\n");
    const std::string msg = error_of([&] { build_parts(load_scenario(s)); });
    EXPECT_THAT(msg, HasSubstr(s + ":7: plant_overrides.ky: expected a number > 0, got -2")) << msg;
  }
  {
    // sample_time_s is read at load: [1e-7, 1] closed, on, inside and past both ends, from the
    // override.
    for (const char* ok : {"1.0e-7", "1.0000001e-7", "1", "0.9999999"}) {
      const std::string s = scenario(
          "../plants/p.yaml", std::string("plant_overrides: { sample_time_s: ") + ok + " }\n");
      EXPECT_EQ(load_scenario(s).sample_time_s, std::stod(ok)) << ok;
    }
    for (const char* bad : {"9.999999e-08", "1.0000001"}) {
      const std::string s = scenario(
          "../plants/p.yaml", std::string("plant_overrides: { sample_time_s: ") + bad + " }\n");
      EXPECT_EQ(
          error_of([&] { load_scenario(s); }),
          s + ":6: plant_overrides.sample_time_s: expected a number in [1e-07, 1], got " + bad)
          << bad;
    }
  }
  {
    // A seek past an overridden last_track names the scenario as the file that gives last_track.
    const std::string s =
        scenario("../plants/p.yaml",
                 "plant_overrides: { last_track: 500 }\nseeks:\n  - { at_s: 0.05, target: 600 }\n");
    EXPECT_THAT(error_of([&] { load_scenario(s); }),
                HasSubstr(s +
                          ":8: seeks[0].target: seek beyond the plant's stroke: expected a target "
                          "in [0, 500] (last_track of " +
                          s + "), got 600"));
  }
  {
    // plant_overrides itself must be a mapping (a list or a number is refused, not ignored).
    for (const char* bad : {"[input_limit, 0.4]", "0.4"}) {
      const std::string s =
          scenario("../plants/p.yaml", std::string("plant_overrides: ") + bad + "\n");
      EXPECT_EQ(error_of([&] { load_scenario(s); }),
                s + ":6: plant_overrides: expected a mapping of plant keys to override")
          << bad;
    }
  }
  {
    // The variation case from the command line (sim --cases, loop --case) is named so.
    const std::string s = scenario("../plants/p.yaml");
    Overrides o;
    o.variation_case = 3;
    const std::string msg = error_of([&] { build_parts(load_scenario(s, o)); });
    EXPECT_THAT(msg, HasSubstr("the command line (--cases or --case): variation_case: unknown key"))
        << msg;
  }
}

// A key given twice in a file the scenario names is refused in that file, at both lines.
TEST_F(IncludedFileLines, DuplicateKeyInAnIncludedPlantFile) {
  const std::string p = plant("sample_time_s: 2.0e-4", "\nkv: 900\n");  // kv first on line 7
  const std::string s = scenario("../plants/p.yaml");
  EXPECT_THAT(error_of([&] { load_scenario(s); }),
              HasSubstr(s + ":2: plant: cannot load the file it names: " +
                        fs::path(p).lexically_normal().string() +
                        ":12: kv: the key 'kv' is given twice in one mapping, at lines 7 and 12; "
                        "expected each key once"));
}

TEST_F(IncludedFileLines, DuplicateKeyInAnIncludedControllerFile) {
  plant("sample_time_s: 2.0e-4");
  const std::string c = write("c.yaml", "law: pd_lead\nkp: 1\nkd: 2\nlaw: pd_lead\n");
  const std::string s = write("scenarios/s.yaml",
                              "plant: ../plants/p.yaml\ncontroller: ../c.yaml\nrefgen: { profile: "
                              "step }\nduration_s: 0.2\n");
  EXPECT_THAT(error_of([&] { load_scenario(s); }),
              HasSubstr(fs::path(c).lexically_normal().string() +
                        ":4: law: the key 'law' is given twice in one mapping, at lines 1 and 4; "
                        "expected each key once"));
}

// A FIFO named as the plant file is refused at once (never opened for a blocking read; were it, the
// writer below would end the read after 3 s with another message).
TEST_F(IncludedFileLines, AFifoAsThePlantFileIsRefusedAtOnce) {
  const std::string fifo = (dir_ / "plants" / "p.yaml").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string s = scenario("../plants/p.yaml");
  const auto [msg, elapsed_s] = test_support::read_with_the_fifo_released_after_3_s(
      fifo, [&] { return error_of([&] { load_scenario(s); }); });
  EXPECT_EQ(msg, s + ":2: plant: cannot load the file it names: " +
                     fs::path(fifo).lexically_normal().string() +
                     ": a FIFO (named pipe), expected a regular YAML file");
  EXPECT_LT(elapsed_s, 1.0);
}

// Inputs the scenario fuzz target (tests/fuzz/scenario_fuzz.cpp) is about: whatever the YAML, the
// loader refuses it with a ConfigError naming file and line, and never with another exception.
TEST(ScenarioOddYaml, ANonScalarKeyIsAConfigError) {
  for (const char* text : {"{[1, 2]: 3}\n", "? [a, b]\n: 1\nduration_s: 1\n", "? {a: 1}\n: 2\n"}) {
    TempScenario t(text, "odd_key");
    try {
      load_scenario(t.path);
      ADD_FAILURE() << "loaded: " << text;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(t.path + ":1")) << text;
      EXPECT_THAT(e.what(), HasSubstr("expected a key")) << text;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a ConfigError for " << text << ": " << e.what();
    }
  }
}

// The 26.4 kHz scenarios take their realtime: section from config/realtime/ieej_26k4.yaml
// (docs/scenarios.md, "include"): each reads the values the block pasted into each of them gave,
// and the default of every key the file does not give.
TEST(ScenarioInclude, TheSharedRealtimeFileGivesEachScenarioTheSameSettings) {
  for (const char* name :
       {"config/scenarios/fssmc_follow.yaml", "config/scenarios/ieej_follow.yaml",
        "config/scenarios/ieej_follow_pd_lead.yaml", "config/scenarios/ieej_v2_follow.yaml",
        "config/scenarios/shim_seek.yaml", "config/scenarios/shim_seek_ieej.yaml",
        "config/scenarios/demo_seek_ieej.yaml", "config/scenarios/ieej_follow_rro.yaml",
        "config/scenarios/ieej_follow_best.yaml",
        "examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml"}) {
    const RealtimeSpec rt = load_scenario(std::string(HDD_SOURCE_DIR) + "/" + name).realtime;
    EXPECT_EQ(rt.time_scale, 1.0) << name;
    EXPECT_EQ(rt.plant_clock, PlantClock::spin) << name;
    EXPECT_TRUE(rt.reserve_plant_cpu) << name;
    EXPECT_EQ(rt.controller.priority, 81) << name;
    EXPECT_EQ(rt.controller.cpu, 1) << name;
    EXPECT_EQ(rt.lead_samples, 512) << name;
    EXPECT_EQ(rt.plant.priority, 80) << name;  // defaults
    EXPECT_EQ(rt.plant.cpu, 1) << name;
    EXPECT_EQ(rt.transport, TransportKind::shm) << name;
    EXPECT_EQ(rt.early_wake_us, 0.0) << name;
    EXPECT_TRUE(rt.shield) << name;
  }
}

// Order: the included file < the scenario's own realtime keys < the command line. An error in an
// included key names the included file and its line; a key a realtime section does not have is
// refused in the included file at its line, naming the scenario that includes it.
TEST(ScenarioInclude, TheScenarioOverridesTheIncludedFileAndTheCommandLineBoth) {
  TempScenario t(
      base_text() +
      "realtime:\n  include: ../realtime/ieej_26k4.yaml\n  lead_samples: 64\n  time_scale: 2\n");
  const ScenarioSpec s = load_scenario(t.path);
  EXPECT_EQ(s.realtime.lead_samples, 64);
  EXPECT_EQ(s.realtime.time_scale, 2.0);
  EXPECT_EQ(s.realtime.plant_clock, PlantClock::spin) << "from the included file";
  Overrides o;
  o.time_scale = 4.0;
  EXPECT_EQ(load_scenario(t.path, o).realtime.time_scale, 4.0);
  EXPECT_EQ(load_scenario(t.path, o).realtime.lead_samples, 64);

  const std::string inc = std::string(HDD_SOURCE_DIR) + "/config/scenarios/.tmp_rt_" +
                          std::to_string(::getpid()) + ".yaml";
  std::ofstream(inc) << "plant_clock: sleep\ntransport: udp\n";
  const std::string rel = fs::path(inc).filename().string();
  TempScenario bad(base_text() + "realtime:\n  include: " + rel + "\n");
  EXPECT_EQ(error_of([&] { load_scenario(bad.path); }),
            inc + ":2: realtime.transport: expected one of shm, lcm, got \"udp\"");
  std::ofstream(inc) << "plant_clock: sleep\nseed: 3\n";
  EXPECT_THAT(error_of([&] { load_scenario(bad.path); }),
              HasSubstr(inc + ":2: realtime.seed: unknown key; expected one of: time_scale, "));
  EXPECT_THAT(error_of([&] { load_scenario(bad.path); }),
              HasSubstr("(in the file included by " + bad.path + ":7: realtime.include)"));
  fs::remove(inc);
  EXPECT_THAT(error_of([&] { load_scenario(bad.path); }),
              HasSubstr(bad.path + ":7: realtime.include: cannot include the file it names: " +
                        inc + ": cannot open the file"));
}

// Every command-line override is read where the file's key is, by the same check: out of range, it
// is refused naming the scenario, the flag and the key with the key's own range.
TEST(ScenarioOverrides, EachOverrideIsCheckedByItsKeysOwnRangeNamingTheFlag) {
  auto refusal = [](auto set) {
    Overrides o;
    set(o);
    return error_of([&] { load_scenario(kDemo, o); });
  };
  EXPECT_EQ(refusal([](Overrides& o) { o.time_scale = 0.5; }),
            kDemo + ": --time-scale: realtime.time_scale: expected a number in [1, 1000], got 0.5");
  EXPECT_EQ(refusal([](Overrides& o) { o.spin_us = 1001.0; }),
            kDemo + ": --spin-us: realtime.spin_us: expected a number in [0, 1000], got 1001");
  EXPECT_EQ(refusal([](Overrides& o) { o.transport = "udp"; }),
            kDemo + ": --transport: realtime.transport: expected one of shm, lcm, got \"udp\"");
  EXPECT_EQ(refusal([](Overrides& o) { o.duration_s = 7200.0; }),
            kDemo + ": --duration: duration_s: expected a number in (0, 3600], got 7200");
  Overrides ok;
  ok.time_scale = 1000.0;
  ok.duration_s = 0.05;
  ok.transport = "lcm";
  const ScenarioSpec s = load_scenario(kDemo, ok);
  EXPECT_EQ(s.realtime.time_scale, 1000.0);
  EXPECT_EQ(s.duration_s, 0.05);
  EXPECT_EQ(s.realtime.transport, TransportKind::lcm);
}

// The resolved scenario (DIR/scenario.yaml, which every process of a launch loads) reads back to
// the same real-time settings and run as the scenario with its overrides: a spinning plant clock
// stays spin.
TEST(ScenarioResolved, ReadsBackToTheSameRealtimeSettingsAndRun) {
  for (const char* name : {"config/scenarios/ieej_follow.yaml", "config/scenarios/demo.yaml"}) {
    Overrides o;
    o.duration_s = 0.0125;
    o.transport = "lcm";
    o.spin_us = 2.5;
    const ScenarioSpec spec = load_scenario(std::string(HDD_SOURCE_DIR) + "/" + name, o);
    const fs::path dir =
        fs::temp_directory_path() / ("hdd_resolved_rt_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    write_resolved_scenario((dir / "scenario.yaml").string(), spec);
    const ScenarioSpec back = load_scenario((dir / "scenario.yaml").string());
    fs::remove_all(dir);
    const RealtimeSpec& a = spec.realtime;
    const RealtimeSpec& b = back.realtime;
    EXPECT_EQ(b.plant_clock, a.plant_clock) << name;
    EXPECT_EQ(b.transport, TransportKind::lcm) << name;
    EXPECT_EQ(b.spin_us, 2.5) << name;
    EXPECT_EQ(b.time_scale, a.time_scale) << name;
    EXPECT_EQ(b.early_wake_us, a.early_wake_us) << name;
    EXPECT_EQ(b.reserve_plant_cpu, a.reserve_plant_cpu) << name;
    EXPECT_EQ(b.shield, a.shield) << name;
    EXPECT_EQ(b.lead_samples, a.lead_samples) << name;
    EXPECT_EQ(b.controller.priority, a.controller.priority) << name;
    EXPECT_EQ(b.controller.cpu, a.controller.cpu) << name;
    EXPECT_EQ(b.plant.cpu, a.plant.cpu) << name;
    EXPECT_EQ(back.duration_s, 0.0125) << name;
    EXPECT_EQ(back.samples(), spec.samples()) << name;
  }
  EXPECT_EQ(load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml")
                .realtime.plant_clock,
            PlantClock::spin);
}

}  // namespace
}  // namespace hddservo::scenario
