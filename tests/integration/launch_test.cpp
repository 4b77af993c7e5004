// Integration tests: the real processes, over LCM, inside a private network namespace
// (tools/netns_run). They need root (unshare, SCHED_FIFO) as CI has; they are serial (RUN_SERIAL)
// because real-time processes on two cores disturb each other.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "run_support.hpp"
#include "transport/message_arrays.hpp"

namespace {

using namespace hddservo::integration;

namespace fs = std::filesystem;

// The longest wake-up latency of any real-time loop in a run's summary [ns].
int64_t worst_wake_ns(const nlohmann::json& summary) {
  int64_t worst = 0;
  if (summary.is_object() && summary.contains("timing"))
    for (const auto& [name, t] : summary["timing"].items())
      if (t.contains("wake_latency_ns"))
        worst = std::max(worst, t["wake_latency_ns"].value("max", int64_t{0}));
  return worst;
}

// One real-time launch shared by the tests below (launching is the expensive part).
// This VM stalls a process for milliseconds at times (cyclictest: 460 us in 5 s; seen up to 13 ms
// in a launch). A stall longer than kVmStallNs holds the input for dozens of samples and can break
// the PES bound, through no fault of the loop. So a failed run whose own timing shows such a stall
// is launched once more, and the test says so. A failure without a stall, or a second failure,
// stands.
constexpr int64_t kVmStallNs = 5'000'000;

class LaunchedDemo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    for (int attempt = 1; attempt <= 2; ++attempt) {
      dir_ = out_dir("launch_demo");
      status_ = run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
                        "/config/scenarios/demo.yaml --quiet --duration 3 --out " + dir_,
                    dir_ + "/launch.txt");
      summary_ = read_json(dir_ + "/summary.json");
      const int64_t stall = worst_wake_ns(summary_);
      if (status_ == 0 || stall <= kVmStallNs || attempt == 2) break;
      std::printf("launch_demo: run failed after a %.1f ms VM stall; launching once more\n",
                  stall * 1e-6);
    }
  }
  static std::string dir_;
  static int status_;
  static nlohmann::json summary_;
};
std::string LaunchedDemo::dir_;
int LaunchedDemo::status_ = -1;
nlohmann::json LaunchedDemo::summary_;

TEST_F(LaunchedDemo, RunsToTheEndAndTheSeekSettles) {
  ASSERT_FALSE(summary_.is_null()) << slurp(dir_ + "/launch.txt");
  EXPECT_EQ(status_, 0) << slurp(dir_ + "/launch.txt");
  EXPECT_EQ(summary_["samples"], 15000);  // 3 s at 5 kHz
  ASSERT_EQ(summary_["seeks"].size(), 1u);
  EXPECT_TRUE(summary_["seeks"][0]["settled"].get<bool>());
  EXPECT_TRUE(fs::file_size(dir_ + "/run.lcmlog") > 15000u * 50u)
      << "the log holds every sample's messages";
}

TEST_F(LaunchedDemo, SampleAndMissCountsAgreeBetweenPlantControllerAndMonitor) {
  ASSERT_FALSE(summary_.is_null());
  const auto& plant = summary_["timing"]["plant"];
  const auto& ctl = summary_["timing"]["controller"];
  const auto& msgs = summary_["messages"];
  const int64_t samples = summary_["samples"];
  // Every sample the plant produced was published (and seen by the monitor) or skipped by an
  // overrun; the monitor saw every published one (loopback multicast does not drop at this rate,
  // and a drop would show here). Of the controller's missed ticks that the plant runs at once, only
  // the newest goes out as a position; the others are in the truth (plant/sample_clock.hpp), where
  // the monitor takes them.
  EXPECT_EQ(plant["cycles"].get<int64_t>() + plant["overruns"].get<int64_t>(), samples);
  EXPECT_EQ(msgs["positions"].get<int64_t>() + msgs["positions_from_truth"].get<int64_t>(),
            plant["cycles"].get<int64_t>());
  EXPECT_EQ(msgs["truths"].get<int64_t>(), plant["cycles"].get<int64_t>());
  // The controller answered what it received; the monitor saw each answer once.
  EXPECT_EQ(msgs["controls"].get<int64_t>(), ctl["cycles"].get<int64_t>());
  EXPECT_LE(ctl["cycles"].get<int64_t>(), plant["cycles"].get<int64_t>());
  // Misses: the plant's count, the truth messages' flags (monitor) and the summary agree; the
  // samples the plant skipped in its own overruns are the ones the monitor found no message for.
  EXPECT_EQ(summary_["control_misses"].get<int64_t>(), plant["deadline_misses"].get<int64_t>());
  EXPECT_EQ(summary_["skipped_samples"].get<int64_t>(), plant["overruns"].get<int64_t>());
  EXPECT_EQ(msgs["duplicates"], 0);
  EXPECT_EQ(msgs["unknown"], 0);
  for (const char* p : {"plant", "controller", "refgen"}) {
    EXPECT_EQ(summary_["timing"][p]["allocations"], 0) << p << " allocated in its real-time loop";
    EXPECT_TRUE(summary_["timing"][p]["realtime"].get<bool>())
        << p << " did not get SCHED_FIFO + mlockall";
  }
}

TEST_F(LaunchedDemo, LogReplaysToTheSameSummary) {
  ASSERT_FALSE(summary_.is_null());
  const std::string rdir = out_dir("launch_demo_replay");
  ASSERT_EQ(
      run(kBin + "/hddservo_replay " + dir_ + "/run.lcmlog --out " + rdir, rdir + "/replay.txt"), 0)
      << slurp(rdir + "/replay.txt");
  const nlohmann::json r = read_json(rdir + "/summary.json");
  EXPECT_EQ(r["digest"], summary_["digest"]);
  EXPECT_EQ(r["samples"], summary_["samples"]);
  EXPECT_EQ(r["pes"], summary_["pes"]);
  EXPECT_EQ(r["seeks"], summary_["seeks"]);
  EXPECT_EQ(r["control_misses"], summary_["control_misses"]);
  EXPECT_EQ(r["timing"], summary_["timing"]);
}

// Every event of the run's log is a project message that decodes as its channel's type (what
// lcm-spy and lcm-logplayer users rely on), apart from LCM's own LCM_SELF_TEST (README, "The run's
// log"). The channel -> type table is written out here, independently of the monitor's ingest.
template <typename Msg>
bool decodes(const lcm::LogEvent& e) {
  Msg m{};
  return hddservo::transport::decode_checked(m, e.data,
                                             e.datalen);  // the whole event, sizes checked
}

TEST_F(LaunchedDemo, LogHoldsOnlyDecodableEvents) {
  ASSERT_FALSE(summary_.is_null());
  const std::map<std::string, bool (*)(const lcm::LogEvent&)> types{
      {"HDD_POSITION", decodes<hddservo::position_t>},
      {"HDD_CONTROL", decodes<hddservo::control_t>},
      {"HDD_REFERENCE", decodes<hddservo::reference_t>},
      {"HDD_SEEK_CMD", decodes<hddservo::seek_command_t>},
      {"HDD_TIMING", decodes<hddservo::loop_timing_t>},
      {"HDD_TRUTH", decodes<hddservo::plant_truth_t>},
      {"HDD_EVENT", decodes<hddservo::event_t>},
      {"HDD_PES_SPECTRUM", decodes<hddservo::pes_spectrum_t>}};
  lcm::LogFile log(dir_ + "/run.lcmlog", "r");
  ASSERT_TRUE(log.good());
  int64_t events = 0, self_tests = 0;
  std::map<std::string, int64_t> undecodable;
  std::map<std::string, int64_t> per_channel;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    ++events;
    ++per_channel[e->channel];
    if (e->channel == "LCM_SELF_TEST") {
      ++self_tests;
      continue;
    }
    const auto t = types.find(e->channel);
    if (t == types.end() || !t->second(*e)) ++undecodable[e->channel];
  }
  // The log holds what the monitor counted (a starved monitor loses messages, but logs what it
  // gets).
  EXPECT_EQ(per_channel["HDD_POSITION"], summary_["messages"]["positions"].get<int64_t>());
  EXPECT_EQ(per_channel["HDD_CONTROL"], summary_["messages"]["controls"].get<int64_t>());
  EXPECT_GT(events, 1000);
  EXPECT_LE(self_tests, 8) << "one per LCM instance";
  std::string list;
  for (const auto& [ch, n] : undecodable) list += " " + ch + " x" + std::to_string(n);
  EXPECT_TRUE(undecodable.empty()) << "events that no project type decodes:" << list;
}

// A decimated live view (`--spy-every 7`) leaves run.lcmlog complete: the monitor takes every
// message from shared memory, so every sample is in the log (each position, or its copy in the
// truth; each control the controller sent; a truth entry for every plant cycle; a reference for
// every sample) and the log replays to the run's summary. The bridge took every position and
// control the log holds and published those of the samples k with k mod 7 = 0 (counted here from
// the log's own seqs).
TEST(Launch, ADecimatedLiveViewLeavesTheLogCompleteAndPublishesEveryNthSample) {
  constexpr int64_t kEvery = 7;
  const std::string dir = out_dir("launch_spy_every");
  ASSERT_EQ(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
                    "/config/scenarios/demo.yaml --quiet --no-report --duration 1 --spy-every " +
                    std::to_string(kEvery) + " --out " + dir,
                dir + "/launch.txt"),
            0)
      << slurp(dir + "/launch.txt");
  const nlohmann::json s = read_json(dir + "/summary.json");
  ASSERT_TRUE(s.is_object());
  const int64_t samples = s["samples"], plant_cycles = s["timing"]["plant"]["cycles"];
  std::set<int64_t> positions, controls, truths, references;
  lcm::LogFile log(dir + "/run.lcmlog", "r");
  ASSERT_TRUE(log.good());
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    if (e->channel == "HDD_POSITION") {
      hddservo::position_t m{};
      ASSERT_TRUE(hddservo::transport::decode_checked(m, e->data, e->datalen));
      EXPECT_TRUE(positions.insert(m.seq).second) << "position " << m.seq << " twice";
    } else if (e->channel == "HDD_CONTROL") {
      hddservo::control_t m{};
      ASSERT_TRUE(hddservo::transport::decode_checked(m, e->data, e->datalen));
      EXPECT_TRUE(controls.insert(m.seq).second) << "control " << m.seq << " twice";
    } else if (e->channel == "HDD_TRUTH") {
      hddservo::plant_truth_t m{};
      ASSERT_TRUE(hddservo::transport::decode_checked(m, e->data, e->datalen));
      for (int64_t k = m.seq; k < m.seq + m.n; ++k) truths.insert(k);
    } else if (e->channel == "HDD_REFERENCE") {
      hddservo::reference_t m{};
      ASSERT_TRUE(hddservo::transport::decode_checked(m, e->data, e->datalen));
      for (int64_t k = m.seq; k <= std::min<int64_t>(m.last_seq, samples - 1); ++k)
        references.insert(k);
    }
  }
  const int64_t overruns = s["timing"]["plant"]["overruns"];
  EXPECT_EQ(static_cast<int64_t>(truths.size()), plant_cycles)
      << "a truth entry for every plant cycle";
  EXPECT_EQ(plant_cycles + overruns, samples);
  EXPECT_EQ(
      static_cast<int64_t>(positions.size()) + s["messages"]["positions_from_truth"].get<int64_t>(),
      plant_cycles);
  EXPECT_EQ(static_cast<int64_t>(controls.size()),
            s["timing"]["controller"]["cycles"].get<int64_t>());
  // The samples without a reference are the ones the refgen itself skipped (none lost on the way).
  EXPECT_EQ(samples - static_cast<int64_t>(references.size()),
            s["timing"]["refgen"]["skipped_inputs"].get<int64_t>());
  EXPECT_TRUE(s["log_complete"].get<bool>());

  std::string stopped, ready;
  for (const auto& e : s["events"]) {
    if (e["process"] != "bridge") continue;
    if (e["kind"] == "ready") ready = e["text"];
    if (e["kind"] == "stopped") stopped = e["text"];
  }
  EXPECT_NE(ready.find("k mod 7 = 0"), std::string::npos) << ready;
  const auto multiples = [&](const std::set<int64_t>& seqs) {
    return std::count_if(seqs.begin(), seqs.end(), [&](int64_t k) { return k % kEvery == 0; });
  };
  const std::string expected_position = "HDD_POSITION " + std::to_string(positions.size()) +
                                        " taken, " + std::to_string(multiples(positions)) +
                                        " published / 0 lost";
  const std::string expected_control = "HDD_CONTROL " + std::to_string(controls.size()) +
                                       " taken, " + std::to_string(multiples(controls)) +
                                       " published / 0 lost";
  EXPECT_NE(stopped.find(expected_position), std::string::npos)
      << expected_position << " in: " << stopped;
  EXPECT_NE(stopped.find(expected_control), std::string::npos)
      << expected_control << " in: " << stopped;
  EXPECT_GT(multiples(positions), samples / kEvery - 2) << "a seventh of the samples, not none";

  const std::string rdir = out_dir("launch_spy_every_replay");
  ASSERT_EQ(
      run(kBin + "/hddservo_replay " + dir + "/run.lcmlog --out " + rdir, rdir + "/replay.txt"), 0)
      << slurp(rdir + "/replay.txt");
  const nlohmann::json r = read_json(rdir + "/summary.json");
  for (const char* key :
       {"digest", "samples", "messages", "pes", "gaps", "control_misses", "timing"})
    EXPECT_EQ(r[key], s[key]) << key;
}

// Lockstep (the plant waits for each control) equals `servo sim` bit for bit, over either
// transport: the demo (PD/lead, step reference), and both shim-profile scenarios, whose references,
// feed-forward and control-ahead fields travel through the refgen and controller processes. Over
// shm the monitor takes the hot channels from shared memory, so these also check that it loses
// nothing there.
nlohmann::json lockstep_launch(const std::string& name, const std::string& transport,
                               const std::string& duration_arg, const std::string& tag = "") {
  const std::string ldir = out_dir("lockstep_" + transport + "_" + name + tag);
  const std::string scenario = kSrc + "/config/scenarios/" + name + ".yaml";
  EXPECT_EQ(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + scenario +
                    " --lockstep --quiet --no-report " + duration_arg + " --transport " +
                    transport + " --out " + ldir,
                ldir + "/launch.txt"),
            0)
      << slurp(ldir + "/launch.txt");
  return read_json(ldir + "/summary.json");
}

nlohmann::json sim_summary(const std::string& name, const std::string& duration_arg) {
  const std::string sdir = out_dir("lockstep_sim_" + name);
  const std::string scenario = kSrc + "/config/scenarios/" + name + ".yaml";
  EXPECT_EQ(run(kBin + "/hddservo_sim " + scenario + " " + duration_arg + " --out " + sdir,
                sdir + "/sim.txt"),
            0)
      << slurp(sdir + "/sim.txt");
  return read_json(sdir + "/summary.json");
}

void expect_equal_runs(const nlohmann::json& l, const nlohmann::json& s, const std::string& what) {
  ASSERT_TRUE(l.is_object() && s.is_object()) << what;
  EXPECT_EQ(l["samples"], s["samples"]) << what;
  EXPECT_EQ(l["control_misses"], 0) << what;
  EXPECT_EQ(l["digest"], s["digest"])
      << what << ": measured positions and controls differ from sim";
  EXPECT_EQ(l["pes"], s["pes"]) << what;
  EXPECT_EQ(l["seeks"], s["seeks"]) << what;
  EXPECT_EQ(l["messages"]["duplicates"], 0) << what;
}

void expect_lockstep_equals_sim(const std::string& name, const std::string& transport,
                                const std::string& duration_arg) {
  expect_equal_runs(lockstep_launch(name, transport, duration_arg), sim_summary(name, duration_arg),
                    transport + " " + name);
}

TEST(Lockstep, OverShmEqualsServoSimBitForBit) {
  expect_lockstep_equals_sim("demo", "shm", "--duration 1");
}
TEST(Lockstep, OverLcmEqualsServoSimBitForBit) {
  expect_lockstep_equals_sim("demo", "lcm", "--duration 1");
}
TEST(Lockstep, ShimSeeksOnVcmEmfOverShmEqualServoSim) {
  expect_lockstep_equals_sim("shim_seek", "shm", "");
}
TEST(Lockstep, ShimSeeksOnIeejV1OverShmEqualServoSim) {
  expect_lockstep_equals_sim("shim_seek_ieej", "shm", "");
}

// Two shared-memory launches at once, each through its own `tools/netns_run` as `servo launch` does
// (so a private network namespace each, even when the suite itself runs inside one): each has its
// own RouDi in its own IPC and mount namespaces, so neither sees the other's hot channels; both
// equal `servo sim`.
TEST(Lockstep, TwoShmLaunchesAtOnceDoNotInterfere) {
  const std::string a = out_dir("twice_a"), b = out_dir("twice_b");
  const std::string scenario = kSrc + "/config/scenarios/demo.yaml";
  auto launch = [&](const std::string& dir) {
    return "env -u HDDSERVO_IN_NETNS " + kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " +
           scenario + " --lockstep --quiet --no-report --duration 1 --transport shm --out " + dir +
           " >" + dir + "/launch.txt 2>&1";
  };
  EXPECT_EQ(run("bash -c '" + launch(a) + " & p=$!; " + launch(b) + " & q=$!; wait $p && wait $q'",
                a + "/both.txt"),
            0)
      << slurp(a + "/launch.txt") << slurp(b + "/launch.txt");
  const nlohmann::json sim = sim_summary("demo", "--duration 1");
  expect_equal_runs(read_json(a + "/summary.json"), sim, "first of two");
  expect_equal_runs(read_json(b + "/summary.json"), sim, "second of two");
}

// A lockstep launch over shm whose monitor gets `signal` mid-run (once run.lcmlog holds 200 kB of
// the 6.9 MB a 4 s demo writes), SIGCONT `resume_after_s` later if nonzero; returns the launcher's
// exit status.
int lockstep_launch_with_monitor_signal(const std::string& dir, const std::string& signal,
                                        double resume_after_s) {
  const std::string script = dir + "/signal_monitor.sh";
  std::ofstream(script)
      << kSrc << "/tools/netns_run " << kBin << "/hddservo_launch " << kSrc
      << "/config/scenarios/demo.yaml --lockstep --quiet --no-report --duration 4 --transport shm "
         "--out "
      << dir << " >" << dir << "/launch.txt 2>&1 &\n"
      << "launch=$!\n"
      << "for i in $(seq 1 1000); do\n"
      << "  [ \"$(stat -c %s " << dir
      << "/run.lcmlog 2>/dev/null || echo 0)\" -gt 200000 ] && break; sleep 0.01\n"
      << "done\n"
      << "monitor=$(pgrep -f 'hddservo_monitor .*--out " << dir << " --mode lockstep' | head -1)\n"
      << "echo \"monitor $monitor\"; kill -" << signal << " \"$monitor\"\n"
      << (resume_after_s > 0
              ? "sleep " + std::to_string(resume_after_s) + "; kill -CONT \"$monitor\"\n"
              : "")
      << "wait $launch\n";
  return run("bash " + script, dir + "/signal_monitor.txt");
}

// Lockstep promises a run equal to `servo sim` that the monitor saw completely, on any machine: its
// shared-memory queues are lossless there and the loop waits for it (transport::Delivery). A
// monitor stopped for 0.4 s mid-run, some 80 times what its 256-message queues hold at the
// lockstep's pace, holds the loop up instead of losing samples (a clocked launch would lose them
// and say so). Without the lossless queues this run loses 4,068 positions (checked), and the demo's
// lockstep launch can lose some with no signal at all (22 in one run), the monitor being only
// crowded off the two CPUs.
TEST(Lockstep, OverShmTheLoopWaitsForAStoppedMonitorSoItMissesNothing) {
  const std::string dir = out_dir("lockstep_monitor_stopped");
  EXPECT_EQ(lockstep_launch_with_monitor_signal(dir, "STOP", 0.4), 0) << slurp(dir + "/launch.txt");
  const nlohmann::json l = read_json(dir + "/summary.json");
  expect_equal_runs(l, sim_summary("demo", "--duration 4"),
                    "a lockstep run with its monitor stopped");
  ASSERT_TRUE(l.is_object());
  EXPECT_EQ(l["monitor_lost_samples"], 0);
  EXPECT_EQ(l["monitor_intake"]["queue_overflows"], 0);
  // The stop did fall inside the run: the intake thread saw it, and a loop process waited through
  // it.
  EXPECT_GE(l["monitor_intake"]["max_poll_gap_ms"].get<double>(), 350.0)
      << l["monitor_intake"].dump();
  double longest_step_s = 0.0;
  for (const char* p : {"plant", "controller", "refgen"})
    longest_step_s =
        std::max(longest_step_s, l["timing"][p]["exec_time_ns"]["max"].get<double>() * 1e-9);
  EXPECT_GE(longest_step_s, 0.2) << "no loop process waited for the stopped monitor";
}

// The other side of a loop that waits for its monitor: the monitor killed mid-run cannot leave the
// loop waiting for ever. The launcher ends the run at once, failed, and summary.json (the
// launcher's own, the monitor having written none) says why.
TEST(Lockstep, AMonitorKilledMidRunEndsTheRunFailedAndTheSummarySaysWhy) {
  const std::string dir = out_dir("lockstep_monitor_killed");
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(lockstep_launch_with_monitor_signal(dir, "KILL", 0.0), 1) << slurp(dir + "/launch.txt");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30))
      << "the launch hung on its dead monitor";
  EXPECT_NE(slurp(dir + "/launch.txt").find("the monitor stopped during the run: killed by signal"),
            std::string::npos)
      << slurp(dir + "/launch.txt");
  const nlohmann::json s = read_json(dir + "/summary.json");
  ASSERT_TRUE(s.is_object()) << "no summary.json";
  EXPECT_EQ(s["passed"], false);
  EXPECT_EQ(s["completed"], false);
  EXPECT_NE(s["failures"].dump().find("the monitor stopped during the run"), std::string::npos)
      << s.dump();
}

// The demo with its realtime section replaced by `realtime` (a flow mapping), launched for
// `duration` s into out_dir(name); returns the run's summary.json (null if none) and its exit
// status.
std::pair<nlohmann::json, int> launch_demo_with_realtime(const std::string& name,
                                                         const std::string& realtime,
                                                         const std::string& duration,
                                                         std::string& dir) {
  dir = out_dir(name);
  std::string text = slurp(kSrc + "/config/scenarios/demo.yaml");
  text = text.substr(0, text.find("\nrealtime:") + 1) + "realtime: " + realtime + "\n";
  const std::string scenario =
      kSrc + "/config/scenarios/." + name + "_" + std::to_string(::getpid()) + ".yaml";
  { std::ofstream(scenario) << text; }
  const int status = run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + scenario +
                             " --quiet --no-report --duration " + duration + " --out " + dir,
                         dir + "/launch.txt");
  fs::remove(scenario);
  return {read_json(dir + "/summary.json"), status};
}

// realtime.reserve_plant_cpu with the 26.4 kHz scenarios' placement (the controller above the plant
// on its CPU), on the demo, with `extra` keys in its realtime section: the launch's summary.json,
// its folder in dir.
nlohmann::json launch_with_reserved_plant_cpu(const std::string& name, const std::string& extra,
                                              std::string& dir) {
  const auto [s, status] =
      launch_demo_with_realtime(name,
                                "{ time_scale: 1.0, reserve_plant_cpu: true, early_wake_us: 10, "
                                "plant: { priority: 80, cpu: 1 }, "
                                "controller: { priority: 81, cpu: 1 }" +
                                    extra + " }",
                                "1", dir);
  EXPECT_TRUE(s.is_object() && s["completed"].get<bool>())
      << slurp(dir + "/launch.txt") << " (exit " << status << ")";
  return s;
}

// The plant and the controller run on the plant's CPU, every other process elsewhere, as each one's
// Cpus_allowed_list in summary.json's cpu section says.
void expect_only_the_loops_on_the_plants_cpu(const nlohmann::json& s) {
  EXPECT_EQ(s["cpu"]["plant"]["cpus_allowed"], "1");
  EXPECT_EQ(s["cpu"]["controller"]["cpus_allowed"], "1");
  for (const char* p : {"monitor", "refgen", "bridge", "roudi"})
    EXPECT_EQ(s["cpu"][p]["cpus_allowed"], "0") << p << " may run on the plant's CPU";
}

// Reserved, and not shielded (realtime.shield is off by default): the run still runs to its end,
// and its shield section is null.
TEST(Launch, ReservePlantCpuKeepsEveryOtherProcessOffThePlantsCpu) {
  std::string dir;
  const nlohmann::json s = launch_with_reserved_plant_cpu("reserve_plant_cpu", "", dir);
  ASSERT_TRUE(s.is_object()) << slurp(dir + "/launch.txt");
  expect_only_the_loops_on_the_plants_cpu(s);
  EXPECT_TRUE(s.contains("shield") && s["shield"].is_null()) << s.dump();
}

// With realtime.shield: true the CPU shield is applied before the first process on CPU 1: the two
// loops' threads (one each) in the loop's cpuset, and all put back; or, where it cannot apply (not
// root, another run's loop on CPU 1), the reason, and the run as without it.
TEST(Launch, ReservePlantCpuWithTheShieldPutsOnlyTheLoopsThreadsInTheLoopsCpuset) {
  std::string dir;
  const nlohmann::json s =
      launch_with_reserved_plant_cpu("reserve_plant_cpu_shield", ", shield: true", dir);
  ASSERT_TRUE(s.is_object()) << slurp(dir + "/launch.txt");
  expect_only_the_loops_on_the_plants_cpu(s);
  const nlohmann::json& shield = s["shield"];
  ASSERT_TRUE(shield.is_object()) << s.dump();
  EXPECT_EQ(shield["cpu"], 1);
  if (shield["applied"].get<bool>()) {
    EXPECT_EQ(shield["loop_threads"], (nlohmann::json{{"controller", 1}, {"plant", 1}}));
    EXPECT_TRUE(shield["restored"].get<bool>()) << shield.dump();
    EXPECT_GT(shield["tasks_moved"].get<int>(), 0);
    // Given back as soon as the loop is gone: after the plant and the controller ended, before the
    // observers were told to stop (processes.*.ended_at_s and restored_at_s are on the launch's
    // clock), so they stop, and the monitor writes its summary, with every CPU. The bridge and
    // RouDi end only when told (the monitor may end by itself, on the plant's "stopped" event,
    // before the controller has).
    const double restored_at = shield["restored_at_s"].get<double>();
    for (const char* loop : {"plant", "controller"})
      EXPECT_GE(restored_at, s["processes"][loop]["ended_at_s"].get<double>())
          << loop << ": " << s["processes"].dump();
    for (const char* observer : {"bridge", "roudi"})
      EXPECT_LT(restored_at, s["processes"][observer]["ended_at_s"].get<double>())
          << observer << ": " << s["processes"].dump();
  } else {
    EXPECT_FALSE(shield["problems"].empty()) << shield.dump();
  }
  EXPECT_FALSE(fs::exists("/sys/fs/cgroup/cpuset/hddservo_loop")) << "the shield was left in place";
}

// realtime.plant_clock: spin, in the 26.4 kHz scenarios' placement, on the demo: the plant's loop
// runs at SCHED_OTHER nice -20 on its reserved CPU and its helpers at nice 0 elsewhere, the
// controller above it at SCHED_FIFO 81, as summary.json's cpu.<process>.scheduling reports from
// /proc; and the run reaches its end with every sample answered. The same scenario with the
// sleeping clock has the plant at SCHED_FIFO 80.
TEST(Launch, ASpinningPlantRunsAtNiceMinus20OnItsReservedCpuUnderTheFifoController) {
  for (const std::string clock : {"spin", "sleep"}) {
    std::string dir;
    const auto [s, status] = launch_demo_with_realtime(
        "plant_clock_" + clock,
        "{ time_scale: 1.0, reserve_plant_cpu: true, plant_clock: " + clock +
            ", plant: { priority: 80, cpu: 1 }, controller: { priority: 81, cpu: 1 } }",
        "1.5", dir);
    ASSERT_TRUE(s.is_object()) << slurp(dir + "/launch.txt");
    EXPECT_TRUE(s["completed"].get<bool>())
        << slurp(dir + "/launch.txt") << " (exit " << status << ")";
    const std::string plant = s["cpu"]["plant"]["scheduling"],
                      controller = s["cpu"]["controller"]["scheduling"];
    EXPECT_EQ(controller.rfind("SCHED_FIFO 81 x1", 0), 0u) << controller;
    if (clock == "spin") {
      EXPECT_EQ(plant.rfind("SCHED_OTHER nice -20 x1, SCHED_OTHER nice 0 x", 0), 0u) << plant;
      EXPECT_EQ(s["timing"]["plant"]["realtime"], true)
          << "a pinned spinner with its memory locked is real-time";
    } else {
      EXPECT_EQ(plant.rfind("SCHED_FIFO 80 x1, SCHED_OTHER nice 0 x", 0), 0u) << plant;
    }
    EXPECT_EQ(s["cpu"]["plant"]["cpus_allowed"], "1");
  }
}

// A full disk: --out on a 2 MB tmpfs (mounted in a mount namespace of the test's own, so nothing is
// left on the machine), which the demo's log (about 1.7 MB/s) fills within the 2 s run. The run
// goes on; the verdict on stdout names each file that could not be written with the system's error,
// the log as incomplete, and carries the plant's own safety report and the write gate; summary.json
// is either a whole JSON document or absent, never a truncated one, and no temporary file is left.
TEST(Launch, AFullDiskIsNamedInTheVerdictWithTheFileAndTheErrorAndTheRunFails) {
  const std::string dir = out_dir("disk_full"), full = dir + "/full";
  fs::create_directories(full);
  const std::string script = "set -e; mount -t tmpfs -o size=2m tmpfs " + full + "; rc=0; " + kSrc +
                             "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
                             "/config/scenarios/demo.yaml --quiet --duration 2 --out " + full +
                             " >" + dir + "/launch.txt 2>&1 || rc=$?; ls -a " + full + " >" + dir +
                             "/files.txt; if [ -e " + full + "/summary.json ]; then cp " + full +
                             "/summary.json " + dir + "/; fi; exit $rc";
  const int status =
      run("unshare -m --propagation private sh -c '" + script + "'", dir + "/unshare.txt");
  const std::string out = slurp(dir + "/launch.txt");
  EXPECT_EQ(status, 1) << slurp(dir + "/unshare.txt") << out;
  EXPECT_NE(out.find("FAILED:"), std::string::npos) << out;
  EXPECT_NE(out.find("/run.lcmlog: cannot write (No space left on device) after "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("messages: the log is incomplete"), std::string::npos) << out;
  EXPECT_NE(out.find("/summary.json: cannot write (write "), std::string::npos) << out;
  // The monitor's verdict reached the launcher without a file (its summary_unwritten event): the
  // plant's safety report and the write gate are in the verdict.
  EXPECT_NE(out.find("safety (the plant's report, via the monitor): retracts 0"), std::string::npos)
      << out;
  EXPECT_NE(out.find("  write gate: inhibited "), std::string::npos) << out;
  const std::string files = slurp(dir + "/files.txt");
  EXPECT_EQ(files.find(".tmp."), std::string::npos) << files;
  EXPECT_NE(files.find("run.lcmlog"), std::string::npos) << files;
  if (files.find("summary.json") != std::string::npos) {
    EXPECT_TRUE(read_json(dir + "/summary.json").is_object())
        << "a truncated summary.json: " << slurp(dir + "/summary.json");
  }
}

// A seek command beyond the stroke is refused by the refgen with a reason, and the launch reports
// it.
TEST(Launch, BadScenarioIsRefusedBeforeAnythingStarts) {
  const std::string dir = out_dir("bad_scenario");
  const std::string bad = dir + "/bad.yaml";
  std::ofstream(bad)
      << "plant: " << kSrc << "/config/plants/skeleton_double_integrator.yaml\ncontroller: " << kSrc
      << "/config/controllers/pd_lead_skeleton.yaml\nrefgen: { profile: step }\nduration_s: 1\n"
         "seeks:\n  - { at_s: 0.1, target: -5 }\n";
  EXPECT_EQ(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + bad + " --out " + dir,
                dir + "/launch.txt"),
            2);
  const std::string text = slurp(dir + "/launch.txt");
  EXPECT_NE(text.find("seeks[0].target: seek beyond the plant's stroke"), std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(dir + "/run.lcmlog")) << "nothing was started";
}

}  // namespace
