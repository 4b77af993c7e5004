// The run report (report/report.hpp) and the run record it reads (scenario/run.hpp): every number
// on the page equals summary.json, the resolved scenario reruns to the same digest, the trace CSV
// reads back exactly, the histogram bins in the summary are the recorded ones.
#include "report/report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "scenario/run.hpp"

namespace hddservo::scenario {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kScenarios = std::string(HDD_SOURCE_DIR) + "/config/scenarios/";

std::string temp_dir(const std::string& name) {
  const std::string d =
      std::string(HDD_BINARY_DIR) + "/report_test_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Loop timing as a live run would report it, from a deterministic pattern: wake latencies of 3..62
// us with one 2.5 ms stall (overflow: past the 1000 1-us bins), exec times of 5..24 us.
std::vector<monitor::LoopTimingStats> synthetic_timing() {
  std::vector<monitor::LoopTimingStats> v;
  for (const char* name : {"controller", "plant"}) {
    monitor::LoopTimingStats s;
    s.process = name;
    s.realtime = true;
    s.period_ns = 200000;
    s.cycles = 10000;
    s.overruns = name[0] == 'p' ? 3 : 0;
    s.deadline_misses = name[0] == 'p' ? 7 : 2;
    s.missing_inputs = 1;
    for (int64_t k = 0; k < s.cycles; ++k) {
      s.wake.record(k == 4321 ? 2'500'000 : 3000 + (k * 7919) % 60000, k);
      s.exec.record(5000 + (k * 104729) % 20000, k);
    }
    v.push_back(s);
  }
  return v;
}

// A demo run's directory as a launch leaves it: summary.json (with timing and events), trace.csv,
// scenario.yaml and machine.json.
std::string demo_run_directory(const std::string& name) {
  const std::string dir = temp_dir(name);
  Overrides o;
  o.duration_s = 6.0;  // both of demo.yaml's seeks (0.5 s and 5.0 s)
  const ScenarioSpec spec = load_scenario(kScenarios + "demo.yaml", o);
  const SimResult r = simulate(spec);
  const ScenarioParts parts = build_parts(spec);
  json summary =
      monitor::summarize(r.trace, r.seeks, synthetic_timing(),
                         run_info(spec, parts.plant->info(), parts.law->name(), "launch"));
  summary["events"] = json::array(
      {{{"process", "plant"}, {"kind", "started"}, {"seq", 0}, {"text", "clock <running>"}},
       {{"process", "refgen"},
        {"kind", "seek_rejected"},
        {"seq", 1234},
        {"text", "beyond & out"}}});
  summary["skipped_runs"] = json::array({json::array({2000, 3}), json::array({9000, 1})});
  summary["skipped_samples"] = 4;
  monitor::write_json(dir + "/summary.json", summary);
  write_trace_csv(dir + "/trace.csv", r.trace);
  write_run_record(dir, spec);
  return dir;
}

struct PageNumber {
  std::string key;
  double scale = 1.0;
  std::string text;
  bool null = false;
};

std::vector<PageNumber> page_numbers(const std::string& html) {
  // Spans as render_report writes them: <span class='n' data-key='K' data-scale='S'[
  // data-null='1']>TEXT</span>
  const std::regex span(
      "<span class='n' data-key='([^']*)' data-scale='([^']*)'( data-null='1')?>([^<]*)</span>");
  std::vector<PageNumber> v;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), span); it != std::sregex_iterator();
       ++it)
    v.push_back({(*it)[1], std::stod((*it)[2]), (*it)[4], (*it)[3].matched});
  return v;
}

TEST(Report, EveryNumberOnThePageEqualsTheSummary) {
  const std::string dir = demo_run_directory("numbers");
  const std::string html = report::render_report(report::read_run_directory(dir));
  std::ifstream in(dir + "/summary.json");
  const json summary = json::parse(in);
  const std::vector<PageNumber> numbers = page_numbers(html);
  // The unit each number is shown in, as the page's headers say: nanoseconds as microseconds, seek
  // times in milliseconds, the sample time in microseconds, everything else as in summary.json.
  auto shown_scale = [&summary](const std::string& key) {
    if (key.rfind("/criteria/", 0) == 0)
      return summary.at(json::json_pointer(key.substr(0, key.rfind('/')) + "/name")) ==
                     "settle_time_max_s"
                 ? 1e3
                 : 1.0;
    if (key.find("_ns") != std::string::npos) return 1e-3;
    if (key.find("settling_time_s") != std::string::npos ||
        key.find("settle_window_s") != std::string::npos)
      return 1e3;
    if (key == "/sample_time_s") return 1e6;
    return 1.0;
  };
  std::set<std::string> keys;
  for (const PageNumber& n : numbers) {
    keys.insert(n.key);
    EXPECT_EQ(n.scale, shown_scale(n.key)) << n.key;
    const json::json_pointer ptr(n.key);
    ASSERT_TRUE(summary.contains(ptr)) << n.key << " is on the page but not in summary.json";
    const json& v = summary.at(ptr);
    if (n.null) {
      EXPECT_TRUE(v.is_null()) << n.key;
      continue;
    }
    if (v.is_boolean()) {
      EXPECT_EQ(n.text, v.get<bool>() ? "yes" : "no") << n.key;
      continue;
    }
    ASSERT_TRUE(v.is_number()) << n.key;
    const double shown = std::stod(n.text), expected = v.get<double>() * n.scale;
    // Integers are printed exactly; others to 6 significant digits (relative error <= 5e-6).
    if (v.is_number_integer() && n.scale == 1.0)
      EXPECT_EQ(static_cast<int64_t>(shown), v.get<int64_t>()) << n.key;
    else
      EXPECT_NEAR(shown, expected, 5e-6 * std::abs(expected) + 1e-300)
          << n.key << " shows " << n.text;
  }
  // The page shows every number a servo engineer reads from the summary (an omission fails here).
  std::vector<std::string> required = {"/samples",         "/pes/total_3sigma", "/pes/rms",
                                       "/pes/mean",        "/pes/samples",      "/control_misses",
                                       "/skipped_samples", "/settle_band",      "/rt"};
  for (size_t i = 0; i < summary["criteria"].size(); ++i)
    for (const char* f : {"bound", "measured"})
      required.push_back("/criteria/" + std::to_string(i) + "/" + f);
  for (size_t i = 0; i < summary["seeks"].size(); ++i)
    for (const char* f : {"from", "target", "settling_time_s", "overshoot", "peak_abs_u"})
      required.push_back("/seeks/" + std::to_string(i) + "/" + f);
  for (const char* p : {"controller", "plant"}) {
    for (const char* f : {"period_ns", "cycles", "deadline_misses", "overruns", "allocations"})
      required.push_back(std::string("/timing/") + p + "/" + f);
    for (const char* h : {"wake_latency_ns", "exec_time_ns"})
      for (const char* q : {"p50", "p99", "p999", "max"})
        required.push_back(std::string("/timing/") + p + "/" + h + "/" + q);
  }
  for (const std::string& k : required) EXPECT_TRUE(keys.count(k)) << k << " is not on the page";
  EXPECT_EQ(summary["seeks"].size(), 2u);
  EXPECT_EQ(summary["criteria"].size(),
            4u);  // demo.yaml's two criteria, the skipped samples and the allocation rule
  EXPECT_GT(numbers.size(), 60u);
  // The verdict badge says what the summary says.
  const bool passed = summary["passed"].get<bool>();
  EXPECT_NE(html.find(passed ? "'verdict pass'>PASSED" : "'verdict fail'>FAILED"),
            std::string::npos);
}

TEST(Report, PageIsSelfContainedAndHasEverySection) {
  const std::string dir = demo_run_directory("sections");
  const std::string path = report::write_report(dir);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string html = ss.str();
  for (const char* id : report::kReportSections)
    EXPECT_NE(html.find(std::string("<section id='") + id + "'>"), std::string::npos) << id;
  EXPECT_EQ(html.find("://"), std::string::npos) << "no URL of any scheme";
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
  const std::regex href("href='([^']*)'");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href); it != std::sregex_iterator();
       ++it)
    EXPECT_EQ((*it)[1].str().front(), '#') << "only links inside the page: " << (*it)[1];
  // Event text is escaped, and the figures are there: 2 processes x 2 histograms, timeline, seeks,
  // spectrum.
  EXPECT_NE(html.find("clock &lt;running&gt;"), std::string::npos);
  EXPECT_NE(html.find("beyond &amp; out"), std::string::npos);
  size_t svgs = 0;
  for (size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1))
    ++svgs;
  EXPECT_EQ(svgs, 8u);  // and the loop section
  EXPECT_NE(html.find("name: demo"), std::string::npos) << "the resolved scenario is shown";
}

TEST(Report, MissingTraceLeavesTheNumbersAndSaysSo) {
  const std::string dir = demo_run_directory("no_trace");
  fs::remove(dir + "/trace.csv");
  const std::string html = report::render_report(report::read_run_directory(dir));
  EXPECT_NE(html.find("trace.csv not found: no timeline"), std::string::npos);
  EXPECT_NE(html.find("data-key='/pes/total_3sigma'"), std::string::npos);
  fs::remove(dir + "/summary.json");
  try {
    report::read_run_directory(dir);
    FAIL() << "a directory without summary.json must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("summary.json"), std::string::npos) << e.what();
  }
}

TEST(Report, SummaryCarriesTheHistogramBins) {
  const json s = monitor::summarize(monitor::Trace{}, {}, synthetic_timing(), monitor::RunInfo{});
  const json& h = s["timing"]["plant"]["wake_latency_ns"];
  // Independent count of the pattern: 3000 + (k * 7919) % 60000 ns lands in bin value / 1000.
  std::map<int64_t, int64_t> expected;
  for (int64_t k = 0; k < 10000; ++k)
    if (k != 4321) ++expected[(3000 + (k * 7919) % 60000) / 1000];
  std::map<int64_t, int64_t> got;
  for (const auto& b : h["bins"]) got[b[0].get<int64_t>()] = b[1].get<int64_t>();
  EXPECT_EQ(got, expected);
  EXPECT_EQ(h["overflow"], 1);
  EXPECT_EQ(h["max"], 2'500'000);
  EXPECT_EQ(h["max_seq"], 4321);
}

TEST(Report, ResolvedScenarioRunsToTheSameDigest) {
  for (const char* name : {"demo.yaml", "ieej_follow.yaml", "fssmc_follow.yaml"}) {
    Overrides o;
    o.duration_s = 0.3;
    o.seed = 11;
    const ScenarioSpec spec = load_scenario(kScenarios + name, o);
    const std::string dir = temp_dir("resolved");
    write_run_record(dir, spec);
    const ScenarioSpec again = load_scenario(dir + "/scenario.yaml");
    EXPECT_EQ(again.seed, 11u) << name;
    EXPECT_EQ(again.duration_s, 0.3) << name;
    EXPECT_EQ(again.seeks.size(), spec.seeks.size()) << name;
    EXPECT_EQ(simulate(again).summary.as_json()["digest"],
              simulate(spec).summary.as_json()["digest"])
        << name;
    const json m = json::parse(std::ifstream(dir + "/machine.json"));
    EXPECT_EQ(m["cpus_online"].get<long>(), sysconf(_SC_NPROCESSORS_ONLN));
  }
}

TEST(Report, TraceCsvReadsBackExactly) {
  Overrides o;
  o.duration_s = 0.2;
  const SimResult r = simulate(load_scenario(kScenarios + "demo.yaml", o));
  const std::string dir = temp_dir("csv");
  write_trace_csv(dir + "/trace.csv", r.trace);
  const Trace t = report::read_trace_csv(dir + "/trace.csv", r.trace.sample_time_s);
  ASSERT_EQ(t.size(), r.trace.size());
  EXPECT_EQ(t.measured, r.trace.measured);
  EXPECT_EQ(t.true_position, r.trace.true_position);
  EXPECT_EQ(t.target, r.trace.target);
  EXPECT_EQ(t.applied_u, r.trace.applied_u);
  EXPECT_EQ(t.control_missed, r.trace.control_missed);
}

}  // namespace
}  // namespace hddservo::scenario
