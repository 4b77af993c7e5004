// summary.json's record (monitor/summary_record.hpp): what it writes reads back to the same bytes,
// a file with a key it does not have or a value of another type is refused naming the key's path,
// the verdict has one rule, and docs/summary_json.md documents exactly the record's keys.
#include "monitor/summary_record.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "monitor/live_status.hpp"
#include "monitor/summary.hpp"

namespace hddservo::monitor {
namespace {

// A run with a seek, a rotating plant's benchmark window, a write gate and a plant timing report:
// most of the monitor's sections are set.
Summary sample_summary() {
  Trace t;
  t.sample_time_s = 1e-4;
  t.resize(2000);
  for (size_t k = 0; k < t.size(); ++k) {
    t.seek_id[k] = 1;
    t.target[k] = 10.0;
    t.true_position[k] = t.measured[k] = 10.0 + 1e-3 * std::sin(0.1 * static_cast<double>(k));
  }
  RunInfo info;
  info.scenario = "sample";
  info.mode = "launch";
  info.plant = "double_integrator";
  info.law = "pd_lead";
  info.sectors_per_revolution = 100;
  info.write_fault_threshold = 0.5;
  info.criteria.pes_3sigma_max = 1.0;
  info.criteria.deadline_misses_max = 3;
  LoopTimingStats plant;
  plant.process = "plant";
  plant.realtime = true;
  plant.cycles = 2000;
  plant.wake.record(1500, 7);
  Summary s = summarize(t, seeks_from_trace(t, 0.0), {plant}, info);
  add_safety(s, nlohmann::json::parse(R"({"retracts": 0, "crash_stop_hits": 0,
      "emulator": {"emulator_stalls": 1, "emulator_stall_wall_s": 0, "emulator_stall_max_s": 0.002,
                   "emulator_stall_longest": [{"seq": 12, "wall_s": 0.002}]}})"));
  s.ended_early = false;
  return s;
}

TEST(SummaryRecord, WhatItWritesReadsBackToTheSameBytes) {
  const Summary s = sample_summary();
  const std::string text = s.as_json().dump(2);
  ASSERT_TRUE(s.pes->benchmark.has_value()) << text;
  ASSERT_TRUE(s.write_gate->has_value()) << text;
  const Summary back = summary_from_json(nlohmann::json::parse(text), "sample");
  EXPECT_EQ(back.as_json().dump(2), text);
  // A stall of 0 s printed by the plant as `0` stays an integer (Number keeps the writer's kind).
  EXPECT_EQ(nlohmann::json(back.plant->emulator_stall_wall_s->value).dump(), "0");
  EXPECT_EQ(back.pes->benchmark->sectors_per_revolution, 100);
}

TEST(SummaryRecord, AKeyItDoesNotHaveOrAValueOfAnotherTypeIsRefusedByItsPath) {
  const nlohmann::json good = sample_summary();
  auto error_of = [](const nlohmann::json& j) {
    try {
      (void)summary_from_json(j, "x/summary.json");
    } catch (const SummaryKeyError& e) {
      return std::make_pair(e.path, std::string(e.what()));
    }
    return std::make_pair(std::string("<none>"), std::string());
  };
  nlohmann::json top = good;
  top["effective_rate_hz"] = 5000.0;
  EXPECT_EQ(error_of(top).first, "effective_rate_hz");
  EXPECT_NE(error_of(top).second.find(
                "x/summary.json: summary.json: key `effective_rate_hz`: not a summary.json key"),
            std::string::npos)
      << error_of(top).second;
  nlohmann::json nested = good;
  nested["pes"]["benchmark"]["rpe_3sigma"] = 1.0;
  EXPECT_EQ(error_of(nested).first, "pes.benchmark.rpe_3sigma");
  nlohmann::json typed = good;
  typed["pes"]["rms"] = "0.1";
  EXPECT_EQ(error_of(typed).first, "pes.rms");
  nlohmann::json in_map = good;
  in_map["timing"]["plant"]["cycles"] = 1.5;
  EXPECT_EQ(error_of(in_map).first, "timing.cycles")
      << "a map entry's error names the key under the map";
  nlohmann::json missing = good;
  missing["seeks"][0].erase("target");
  EXPECT_EQ(error_of(missing).first, "seeks.target");
  EXPECT_NE(error_of(missing).second.find("missing"), std::string::npos)
      << error_of(missing).second;
  nlohmann::json contradicts = good;
  contradicts["passed"] = false;
  EXPECT_EQ(error_of(contradicts).first, "passed");
  EXPECT_EQ(error_of(good).first, "<none>");
}

TEST(SummaryRecord, PassedIsNoFailuresAndNotEndedEarly) {
  Summary s;
  EXPECT_TRUE(s.passed());
  EXPECT_EQ(s.as_json(), nlohmann::json({{"passed", true}, {"failures", nlohmann::json::array()}}));
  s.ended_early = false;
  EXPECT_TRUE(s.passed());
  s.ended_early = true;
  EXPECT_FALSE(s.passed()) << "a run that did not reach its planned end never passes";
  s.ended_early = false;
  s.fail("plant: the head struck a crash stop 1 times");
  EXPECT_FALSE(s.passed());
  EXPECT_FALSE(s.as_json()["passed"].get<bool>());
  EXPECT_TRUE(s.has_failure("plant: the head struck a crash stop 1 times"));
}

TEST(SummaryRecord, KeyListHasEveryNestedKeyWithItsType) {
  std::map<std::string, SummaryKey> keys;
  for (const SummaryKey& k : summary_keys())
    EXPECT_TRUE(keys.emplace(k.path, k).second) << "twice: " << k.path;
  ASSERT_TRUE(keys.count("pes.benchmark.rpe_pp"));
  EXPECT_EQ(keys["pes.benchmark.rpe_pp"].type, "number");
  EXPECT_TRUE(keys["pes.benchmark"].optional);
  EXPECT_EQ(keys["seeks[].settling_time_s"].type, "number");
  EXPECT_TRUE(keys["seeks[].settling_time_s"].nullable);
  EXPECT_EQ(keys["timing.<name>.wake_latency_ns.bins"].type, "array of [integer, integer]");
  EXPECT_EQ(keys["processes.<name>.exit_code"].type, "integer");
  EXPECT_EQ(keys["cases[].case"].type, "integer");
  EXPECT_EQ(keys["passed"].type, "boolean");
  EXPECT_EQ(keys["failures"].type, "array of string");
}

// The core a monitor that cannot write summary.json sends the launcher is a list of the record's
// keys.
TEST(SummaryRecord, TheUnwrittenSummarysCoreKeysAreTheRecords) {
  std::set<std::string> top;
  for (const SummaryKey& k : summary_keys()) top.insert(k.path);
  for (const char* key : kSummaryCoreKeys) EXPECT_TRUE(top.count(key)) << key;
  const nlohmann::json core = summary_core(nlohmann::json(sample_summary()));
  for (const char* key :
       {"passed", "failures", "samples", "rt", "pes", "seeks", "write_gate", "safety", "plant"})
    EXPECT_TRUE(core.contains(key)) << key;
  EXPECT_FALSE(core.contains("timing")) << core.dump();
}

std::string read_doc() {
  std::ifstream in(std::string(HDD_SOURCE_DIR) + "/docs/summary_json.md");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The key names in the first column of the page's table: `a` {`b`, `c`} names a, a.b and a.c; `x[]`
// and `x.<process>` are a list's rows and a map's entries, written `x[]` and `x.<name>` in the key
// list.
std::set<std::string> documented_keys(const std::string& page) {
  std::set<std::string> keys;
  std::istringstream lines(page);
  std::string line;
  bool in_generated = false;
  while (std::getline(lines, line)) {
    if (line == kSummaryKeysBegin) in_generated = true;
    if (line == kSummaryKeysEnd) in_generated = false;
    if (in_generated || line.rfind("| `", 0) != 0) continue;
    const std::string cell = line.substr(2, line.find(" |", 2) - 2);
    std::string parent, last;
    for (size_t i = 0; i < cell.size(); ++i) {
      if (cell[i] == '{') parent = last;
      if (cell[i] == '}') parent.clear();
      if (cell[i] != '`') continue;
      const size_t end = cell.find('`', i + 1);
      std::string key = cell.substr(i + 1, end - i - 1);
      key = std::regex_replace(key, std::regex(R"(\.<[a-z]+>)"), ".<name>");
      last = parent.empty() ? key : parent + "." + key;
      keys.insert(last);
      i = end;
    }
  }
  return keys;
}

TEST(SummaryRecord, TheReferencePageListsExactlyTheRecordsKeys) {
  const std::string page = read_doc();
  ASSERT_FALSE(page.empty()) << "docs/summary_json.md";
  // The generated list is the record's (regenerate: build/tools/hddservo_summary_keys --write
  // docs/summary_json.md).
  const size_t begin = page.find(kSummaryKeysBegin);
  const size_t end = page.find(kSummaryKeysEnd);
  ASSERT_NE(begin, std::string::npos) << "docs/summary_json.md has no generated key list";
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(page.substr(begin, end - begin + std::string(kSummaryKeysEnd).size() + 1),
            summary_key_table());
  // Every key the table describes is the record's; every top-level key of the record has a row.
  std::set<std::string> paths;
  for (const SummaryKey& k : summary_keys()) {
    std::string p = k.path;
    paths.insert(p);
    for (size_t at; (at = p.find("[]")) != std::string::npos;) p.erase(at, 2);
    paths.insert(p);
  }
  const std::set<std::string> documented = documented_keys(page);
  std::set<std::string> documented_top;  // `timing.<process>` documents `timing`
  for (const std::string& d : documented) documented_top.insert(d.substr(0, d.find_first_of(".[")));
  for (const std::string& d : documented) {
    std::string p = d;
    for (size_t at; (at = p.find("[]")) != std::string::npos;) p.erase(at, 2);
    EXPECT_TRUE(paths.count(p)) << "docs/summary_json.md describes `" << d
                                << "`, which summary.json does not have";
  }
  for (const SummaryKey& k : summary_keys()) {
    if (k.path.find_first_of(".[") != std::string::npos) continue;
    EXPECT_TRUE(documented_top.count(k.path))
        << "`" << k.path << "` has no row in docs/summary_json.md's table";
  }
}

}  // namespace
}  // namespace hddservo::monitor
