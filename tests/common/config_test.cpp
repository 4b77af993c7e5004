#include "common/config.hpp"
#include "common/format.hpp"
#include "common/realtime_kinds.hpp"

#include <gmock/gmock.h>
#include "tests/common/fifo_release.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

namespace hddservo {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Config, MalformedYamlNamesFileAndLine) {
  const std::string msg =
      error_of([] { Config::parse("a: 1\nb: [1, 2\nc: 3\n", "plants/bad.yaml"); });
  EXPECT_THAT(msg, HasSubstr("plants/bad.yaml:"));
  EXPECT_THAT(msg, HasSubstr("malformed YAML"));
}

TEST(Config, MissingFileSaysSo) {
  const std::string msg = error_of([] { Config::load_file("/nonexistent/x.yaml"); });
  EXPECT_THAT(msg, HasSubstr("/nonexistent/x.yaml: cannot open the file"));
}

TEST(Config, OutOfRangeNamesKeyLineAndExpectation) {
  const Config c =
      Config::parse("plant:\n  modes:\n    - { zeta: 0.5 }\n    - { zeta: -0.2 }\n", "p.yaml");
  const std::string msg =
      error_of([&] { c.at("plant").at("modes").at(1).number("zeta", Range::closed(0, 1)); });
  EXPECT_EQ(msg, "p.yaml:4: plant.modes[1].zeta: expected a number in [0, 1], got -0.2");
}

TEST(Config, NonNumberIsRefusedWithItsText) {
  const Config c = Config::parse("kv: fast\n", "p.yaml");
  EXPECT_EQ(error_of([&] { c.number("kv", Range::positive()); }),
            "p.yaml:1: kv: expected a number > 0, got \"fast\"");
}

TEST(Config, NanIsRefused) {
  const Config c = Config::parse("kv: .nan\n", "p.yaml");
  EXPECT_THAT(error_of([&] { c.number("kv"); }), HasSubstr("kv: expected a number, got \".nan\""));
}

TEST(Config, MissingKeyIsNamed) {
  const Config c = Config::parse("a: 1\n", "s.yaml");
  EXPECT_THAT(error_of([&] { c.number("sample_time_s"); }),
              HasSubstr("missing required key 'sample_time_s'"));
}

TEST(Config, UnknownKeyIsRefusedWithTheKnownOnes) {
  const Config c = Config::parse("kp: 1\nkd_typo: 2\n", "ctl.yaml");
  const std::string msg = error_of([&] { c.expect_only({"kp", "kd"}); });
  EXPECT_EQ(msg, "ctl.yaml:2: kd_typo: unknown key; expected one of: kp, kd");
}

// An enumerated key of a test's own table: a known name gives its value, an absent key the
// fallback; an unknown name, a list or a mapping fails at the key's line with the names expected.
enum class TestLaw { pd_lead, cnf };
const EnumNames<TestLaw>& test_law_names() {
  static const EnumNames<TestLaw> names{{TestLaw::pd_lead, "pd_lead"}, {TestLaw::cnf, "cnf"}};
  return names;
}

TEST(Config, EnumeratedListsTheExpectedNames) {
  const Config c = Config::parse(
      "name: x\nlaw: fuzzy\nother: cnf\nlist: [pd_lead]\nmap: {pd_lead: 1}\nnone:\n", "ctl.yaml");
  EXPECT_EQ(error_of([&] { c.enumerated("law", test_law_names()); }),
            "ctl.yaml:2: law: expected one of pd_lead, cnf, got \"fuzzy\"");
  EXPECT_EQ(error_of([&] { c.enumerated("law", TestLaw::pd_lead, test_law_names()); }),
            "ctl.yaml:2: law: expected one of pd_lead, cnf, got \"fuzzy\"");
  EXPECT_EQ(c.enumerated("other", test_law_names()), TestLaw::cnf);
  EXPECT_EQ(c.enumerated("other", TestLaw::pd_lead, test_law_names()), TestLaw::cnf);
  // Absent, or written with no value: the fallback; without one, the key is required.
  EXPECT_EQ(c.enumerated("absent", TestLaw::cnf, test_law_names()), TestLaw::cnf);
  EXPECT_EQ(c.enumerated("none", TestLaw::cnf, test_law_names()), TestLaw::cnf);
  EXPECT_EQ(error_of([&] { c.enumerated("absent", test_law_names()); }),
            "ctl.yaml:1: missing required key 'absent'");
  // A value that is not a name at all: refused at its line with the names, not taken as text.
  EXPECT_EQ(error_of([&] { c.enumerated("list", TestLaw::cnf, test_law_names()); }),
            "ctl.yaml:4: list: expected one of pd_lead, cnf, got a list");
  EXPECT_EQ(error_of([&] { c.enumerated("map", test_law_names()); }),
            "ctl.yaml:5: map: expected one of pd_lead, cnf, got a mapping");
}

TEST(Config, IntegerRange) {
  const Config c = Config::parse("n: 7\nm: 2.5\n", "x.yaml");
  EXPECT_EQ(c.integer("n", 1, 10), 7);
  EXPECT_THAT(error_of([&] { c.integer("n", 1, 4); }),
              HasSubstr("n: expected a whole number in [1, 4], got 7"));
  EXPECT_THAT(error_of([&] { c.integer("m", 1, 4); }), HasSubstr("got \"2.5\""));
}

// Range limits: just inside, on and just outside each bound (closed and open), NaN and both
// infinities.
TEST(Config, RangeBoundsInsideOnAndOutside) {
  auto accepts = [](const std::string& value, Range r) {
    const Config c = Config::parse("x: " + value + "\n", "r.yaml");
    return error_of([&] { c.number("x", r); }) == "(no error)";
  };
  const Range closed = Range::closed(-2.0, 3.0);
  EXPECT_TRUE(accepts("-2", closed));
  EXPECT_TRUE(accepts("3", closed));
  EXPECT_TRUE(accepts("-1.999999", closed));
  EXPECT_TRUE(accepts("2.999999", closed));
  EXPECT_FALSE(accepts("-2.000001", closed));
  EXPECT_FALSE(accepts("3.000001", closed));
  const Range positive = Range::positive();
  EXPECT_FALSE(accepts("0", positive));
  EXPECT_FALSE(accepts("-0.0", positive));
  EXPECT_TRUE(accepts("1e-300", positive));
  EXPECT_FALSE(accepts("-1e-300", positive));
  const Range non_negative = Range::non_negative();
  EXPECT_TRUE(accepts("0", non_negative));
  EXPECT_TRUE(accepts("-0.0", non_negative));
  EXPECT_FALSE(accepts("-1e-300", non_negative));
  // Not finite: refused whatever the range, even the unbounded one, with the text as written.
  for (const char* v : {".nan", ".inf", "-.inf", ".NaN", ".Inf"}) {
    EXPECT_FALSE(accepts(v, Range{})) << v;
    EXPECT_FALSE(accepts(v, Range::non_negative())) << v;
  }
  const Config c = Config::parse("x: -.inf\n", "r.yaml");
  EXPECT_EQ(error_of([&] { c.number("x", Range::non_negative()); }),
            "r.yaml:1: x: expected a number >= 0, got \"-.inf\"");
  const Config o = Config::parse("x: 0\n", "r.yaml");
  EXPECT_EQ(error_of([&] { o.number("x", Range::positive()); }),
            "r.yaml:1: x: expected a number > 0, got 0");
  EXPECT_EQ(error_of([&] {
              o.number("x", Range{1e-7, 1.0});
            }),
            "r.yaml:1: x: expected a number in [1e-07, 1], got 0");
}

TEST(Config, IntegerBoundsInsideOnAndOutside) {
  const Config c = Config::parse("lo: 1\nhi: 4\nbelow: 0\nabove: 5\nneg: -1\n", "i.yaml");
  EXPECT_EQ(c.integer("lo", 1, 4), 1);
  EXPECT_EQ(c.integer("hi", 1, 4), 4);
  EXPECT_THAT(error_of([&] { c.integer("below", 1, 4); }),
              HasSubstr("below: expected a whole number in [1, 4], got 0"));
  EXPECT_THAT(error_of([&] { c.integer("above", 1, 4); }),
              HasSubstr("above: expected a whole number in [1, 4], got 5"));
  EXPECT_THAT(error_of([&] { c.integer("neg", 0, 10); }), HasSubstr("got -1"));
  EXPECT_EQ(c.integer("neg", -1, 10), -1);
}

// Messages print the value as written when six digits would round it onto the limit.
TEST(FormatExact, ShortestFormThatGivesTheNumberBack) {
  EXPECT_EQ(format_exact(100000.0), "100000");
  EXPECT_EQ(format_exact(0.0048), "0.0048");
  EXPECT_EQ(format_exact(3.7e-5), "3.7e-05");
  EXPECT_EQ(format_exact(100000.001), "100000.001");
  EXPECT_EQ(format_exact(-0.1), "-0.1");
  EXPECT_EQ(format_exact(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(format_number(100000.001), "100000");  // measured values keep six digits
  const Config c = Config::parse("x: 1.0000001\n", "r.yaml");
  EXPECT_EQ(error_of([&] { c.number("x", Range::closed(0.0, 1.0)); }),
            "r.yaml:1: x: expected a number in [0, 1], got 1.0000001");
}

// yaml-cpp's tree keeps one of two equal keys; the loader refuses the mapping, naming both lines
// and the key, at any depth, in a file on disk as in text.
TEST(Config, DuplicateKeyNamesTheFileBothLinesAndTheKey) {
  EXPECT_EQ(error_of([] { Config::parse("a: 1\nduration_s: 2\nb: 3\nduration_s: 4\n", "s.yaml"); }),
            "s.yaml:4: duration_s: the key 'duration_s' is given twice in one mapping, at lines 2 "
            "and 4; expected each key once");
  EXPECT_EQ(error_of([] {
              Config::parse(
                  "plant:\n  modes:\n    - { zeta: 0.5 }\n    - { zeta: 0.5, zeta: 0.6 }\n",
                  "p.yaml");
            }),
            "p.yaml:4: plant.modes[1].zeta: the key 'zeta' is given twice in one mapping, at lines "
            "4 and 4; expected each key once");
  EXPECT_EQ(
      error_of([] { Config::parse("rt:\n  plant:\n    cpu: 1\n  plant: { cpu: 2 }\n", "r.yaml"); }),
      "r.yaml:4: rt.plant: the key 'plant' is given twice in one mapping, at lines 2 and 4; "
      "expected each key once");
  // The same key in two mappings, or in two entries of a list, is no repeat.
  EXPECT_EQ(error_of([] {
              Config::parse("a: { x: 1 }\nb: { x: 2 }\nl:\n  - { x: 1 }\n  - { x: 2 }\n",
                            "ok.yaml");
            }),
            "(no error)");
  // The values are read as written (the scan does not disturb the tree).
  const Config ok = Config::parse("a: { x: 1 }\nb: { x: 2.5 }\n", "ok.yaml");
  EXPECT_EQ(ok.at("b").number("x"), 2.5);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("dup_" + std::to_string(::getpid()) + ".yaml"))
          .string();
  std::ofstream(path) << "kp: 1\n# the gain again\nkp: 2\n";
  EXPECT_EQ(error_of([&] { Config::load_file(path); }),
            path +
                ":3: kp: the key 'kp' is given twice in one mapping, at lines 1 and 3; expected "
                "each key once");
  std::filesystem::remove(path);
}

// Aliases are not expanded by the scan: a self-referring anchor and a billion laughs load at once.
TEST(Config, AliasesDoNotMultiplyTheScan) {
  std::string laughs = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 12; ++i) {
    laughs += 'a' + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int j = 0; j < 10; ++j)
      laughs += std::string(j ? ", " : "") + "*a" + std::to_string(i - 1);
    laughs += "]\n";
  }
  const auto start = std::chrono::steady_clock::now();
  const Config c = Config::parse(laughs, "laughs.yaml");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_EQ(c.at("a11").size(), 10u);
}

// Every file is checked before it is read: only a regular file, of at most kMaxConfigFileBytes.
class ConfigFileChecks : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("hdd_cfgfile_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(ConfigFileChecks, ADirectoryIsRefusedNamingWhatItIs) {
  EXPECT_EQ(error_of([&] { Config::load_file(dir_.string()); }),
            dir_.string() + ": a directory, expected a regular YAML file");
}

TEST_F(ConfigFileChecks, ADeviceIsRefusedNamingWhatItIs) {
  EXPECT_EQ(error_of([] { Config::load_file("/dev/null"); }),
            "/dev/null: a character device, expected a regular YAML file");
}

TEST_F(ConfigFileChecks, AMissingFileNamesThePath) {
  const std::string path = (dir_ / "none.yaml").string();
  EXPECT_EQ(error_of([&] { Config::load_file(path); }),
            path + ": cannot open the file (No such file or directory)");
}

// A FIFO is refused at once, never opened for a blocking read. (Were it opened so, the writer below
// would let the read end after 3 s, and the message would not be this one.)
TEST_F(ConfigFileChecks, AFifoIsRefusedAtOnce) {
  const std::string fifo = (dir_ / "plant.yaml").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto [msg, elapsed_s] = test_support::read_with_the_fifo_released_after_3_s(
      fifo, [&] { return error_of([&] { Config::load_file(fifo); }); });
  EXPECT_EQ(msg, fifo + ": a FIFO (named pipe), expected a regular YAML file");
  EXPECT_LT(elapsed_s, 1.0);
}

// On the limit (1 MiB = 1048576 bytes) a file loads; one byte past it, it is refused with its size
// and the limit, before it is read.
TEST_F(ConfigFileChecks, SizeLimitOnJustInsideAndJustPast) {
  const size_t limit = size_t{1} << 20;
  auto write_of_size = [&](size_t bytes) {
    const std::string head = "kp: 1.5\n#";
    std::string text = head + std::string(bytes - head.size() - 1, 'x') + "\n";
    const std::string path = (dir_ / ('f' + std::to_string(bytes) + ".yaml")).string();
    std::ofstream(path, std::ios::binary) << text;
    EXPECT_EQ(std::filesystem::file_size(path), bytes);
    return path;
  };
  for (size_t bytes : {limit - 1, limit}) {
    const std::string path = write_of_size(bytes);
    EXPECT_EQ(error_of([&] { EXPECT_EQ(Config::load_file(path).number("kp"), 1.5); }), "(no error)")
        << bytes;
  }
  const std::string past = write_of_size(limit + 1);
  EXPECT_EQ(
      error_of([&] { Config::load_file(past); }),
      past + ": 1048577 bytes, too large: the limit of a configuration file is 1048576 bytes");
}

// A list with a stated maximum: on the limit it loads; the entry past it is refused at its own
// line, while scanning (the malformed text after it is never reached).
TEST(Config, ListLimitRefusesTheEntryPastItAtItsLine) {
  auto list_of = [](int n, const std::string& tail = "") {
    std::string t = "name: x\nseeks:\n";
    for (int i = 0; i < n; ++i) t += "  - { at_s: " + std::to_string(i) + ", target: 1 }\n";
    return t + tail;
  };
  const std::vector<ListLimit> limits = {{"seeks", 3, "per scenario"}};
  EXPECT_EQ(Config::parse(list_of(3), "s.yaml", limits).at("seeks").size(), 3u);
  EXPECT_EQ(error_of([&] { Config::parse(list_of(4), "s.yaml", limits); }),
            "s.yaml:6: seeks[3]: more than 3 entries; expected at most 3 seeks per scenario");
  EXPECT_EQ(error_of([&] { Config::parse(list_of(5, "  - { at_s: [\n"), "s.yaml", limits); }),
            "s.yaml:6: seeks[3]: more than 3 entries; expected at most 3 seeks per scenario");
  // Only the list at that key path: another list, or "seeks" under another key, is not bounded by
  // it.
  EXPECT_EQ(Config::parse("other:\n  seeks: [1, 2, 3, 4, 5]\n", "s.yaml", limits)
                .at("other")
                .at("seeks")
                .size(),
            5u);
  // A flow list goes over on its own line too.
  EXPECT_EQ(error_of([&] { Config::parse("a: 1\nseeks: [1, 2, 3, 4]\n", "s.yaml", limits); }),
            "s.yaml:2: seeks[3]: more than 3 entries; expected at most 3 seeks per scenario");
}

// A grafted entry (plant_overrides onto a plant file) names the file, key path and line it was
// written at; the mapping's own entries keep theirs.
TEST(Config, GraftedEntryNamesItsOwnFileAndLine) {
  Config plant = Config::parse("model: m\nkv: 1\nky: 2\n", "plant.yaml");
  const Config scenario =
      Config::parse("name: s\nplant_overrides:\n  ky: -3\n  bogus: 1\n", "scenario.yaml");
  const Config overrides = scenario.at("plant_overrides");
  for (const std::string& key : overrides.keys()) plant.graft(key, overrides.at(key));
  EXPECT_EQ(plant.number("ky", Range{}), -3.0) << "the override's value wins";
  EXPECT_EQ(error_of([&] { plant.number("ky", Range::positive()); }),
            "scenario.yaml:3: plant_overrides.ky: expected a number > 0, got -3");
  EXPECT_EQ(error_of([&] {
              plant.expect_only({"model", "kv", "ky"});
            }),
            "scenario.yaml:4: plant_overrides.bogus: unknown key; expected one of: model, kv, ky");
  EXPECT_EQ(error_of([&] { plant.number("kv", Range::closed(5, 6)); }),
            "plant.yaml:2: kv: expected a number in [5, 6], got 1");
  EXPECT_EQ(error_of([&] { plant.number("missing"); }),
            "plant.yaml:1: missing required key 'missing'");
}

// A copy of a Config owns its tree: a graft on the copy, or an edit of the copy's tree, leaves the
// original as it was (and the original's edits leave the copy). The copy still names the original's
// lines, and a grafted entry in a copy of a grafted mapping still names its own file and line.
// A copy's marks are its original's tree: assigning another Config over the copy (as a scenario's
// per-case plant is built: copy the spec, then replace its plant) must rebind the copy, never write
// through into the original's tree.
TEST(Config, AssigningOverACopyLeavesTheOriginalWhole) {
  const Config original = Config::parse("model: m\nkv: 1\n", "plant.yaml");
  Config copy = original;
  copy = Config::parse("other: 2\n", "other.yaml");
  EXPECT_EQ(copy.keys(), (std::vector<std::string>{"other"}));
  EXPECT_EQ(original.keys(), (std::vector<std::string>{"model", "kv"}));
  EXPECT_EQ(original.string("model"), "m");
  Config second = original;
  second = copy;  // copy assignment too
  EXPECT_EQ(second.number("other"), 2.0);
  EXPECT_EQ(original.number("kv"), 1.0);
  EXPECT_EQ(error_of([&] { original.number("missing"); }),
            "plant.yaml:1: missing required key 'missing'");
}

TEST(Config, ACopyOwnsItsTreeAndKeepsTheLines) {
  const Config original = Config::parse("model: m\nkv: 1\nmodes:\n  - {f: 90}\n", "plant.yaml");
  Config copy = original;
  const Config scenario = Config::parse("name: s\nplant_overrides:\n  kv: -3\n", "scenario.yaml");
  copy.graft("kv", scenario.at("plant_overrides").at("kv"));
  YAML::Node edited = copy.node();
  edited["model"] = "other";
  edited["modes"][0]["f"] = 120;
  EXPECT_EQ(copy.number("kv"), -3.0);
  EXPECT_EQ(copy.string("model"), "other");
  EXPECT_EQ(copy.at("modes").at(0).number("f"), 120.0);
  EXPECT_EQ(original.number("kv"), 1.0) << "a graft on the copy changed the original";
  EXPECT_EQ(original.string("model"), "m") << "an edit of the copy's tree changed the original";
  EXPECT_EQ(original.at("modes").at(0).number("f"), 90.0);
  // The copy's errors name the lines of the file it came from; its grafted entry names its own.
  const Config again = original;
  EXPECT_EQ(error_of([&] { again.at("modes").at(0).number("f", Range::closed(0, 10)); }),
            "plant.yaml:4: modes[0].f: expected a number in [0, 10], got 90");
  EXPECT_EQ(error_of([&] { again.number("missing"); }),
            "plant.yaml:1: missing required key 'missing'");
  Config grafted = Config::parse("model: m\nkv: 1\n", "plant.yaml");
  grafted.graft("kv", scenario.at("plant_overrides").at("kv"));
  Config grafted_copy = grafted;
  EXPECT_EQ(error_of([&] { grafted_copy.number("kv", Range::positive()); }),
            "scenario.yaml:3: plant_overrides.kv: expected a number > 0, got -3");
  // Assignment copies as well; the original's later edits leave the copy.
  Config assigned = Config::parse("x: 0\n", "other.yaml");
  assigned = original;
  YAML::Node original_tree = original.node();
  original_tree["model"] = "changed later";
  EXPECT_EQ(assigned.string("model"), "m");
  EXPECT_EQ(again.string("model"), "m");
}

TEST(Config, FallbacksApplyOnlyWhenAbsent) {
  const Config c = Config::parse("a: 2\n", "x.yaml");
  EXPECT_EQ(c.number("a", 5.0, Range{}), 2.0);
  EXPECT_EQ(c.number("b", 5.0, Range{}), 5.0);
  EXPECT_EQ(c.string("s", "dflt"), "dflt");
  EXPECT_TRUE(c.boolean("flag", true));
}

// A key grafted into a copy that its original never had (a command-line override of a key the file
// does not give) is read, and refused, as its own file names it.
TEST(Config, AKeyGraftedIntoACopyThatTheOriginalLacksIsReadAndRefusedAsItsOwn) {
  const Config file = Config::parse("name: s\nrealtime:\n  time_scale: 1.0\n", "s.yaml");
  Config copy = file.at("realtime");
  copy = Config(copy);  // a copy: its marks are the original's tree, which has no spin_us
  copy.graft("spin_us", Config(YAML::Node(3.0), "s.yaml: --spin-us", "realtime.spin_us"));
  EXPECT_EQ(copy.number("spin_us"), 3.0);
  EXPECT_EQ(error_of([&] { copy.number("spin_us", Range::closed(0, 1)); }),
            "s.yaml: --spin-us: realtime.spin_us: expected a number in [0, 1], got 3");
  EXPECT_EQ(copy.number("time_scale"), 1.0);
}

// An enumerated key is read through its one table of names: a known name gives its value, an absent
// key the fallback, and anything else fails at the key's line, naming the file, the key path and
// every name.
TEST(ConfigEnum, ReadThroughItsTableAndAnUnknownNameNamesFileKeyLineAndTheNames) {
  const Config c =
      Config::parse("name: s\nrealtime:\n  transport: lcm\n  plant_clock: spinning\n", "scen.yaml");
  const Config rt = c.at("realtime");
  EXPECT_EQ(rt.enumerated("transport", TransportKind::shm, transport_names()), TransportKind::lcm);
  EXPECT_EQ(c.enumerated("absent", TransportKind::shm, transport_names()), TransportKind::shm);
  EXPECT_EQ(error_of([&] { rt.enumerated("plant_clock", plant_clock_names()); }),
            "scen.yaml:4: realtime.plant_clock: expected one of sleep, spin, got \"spinning\"");
  EXPECT_EQ(error_of([&] { c.enumerated("name", transport_names()); }),
            "scen.yaml:1: name: expected one of shm, lcm, got \"s\"");
  // Every name maps back to its value and the value to the name.
  for (const std::string& n : transport_names().names())
    EXPECT_EQ(transport_names().name(*transport_names().find(n)), n);
  EXPECT_EQ(transport_names().names(), (std::vector<std::string>{"shm", "lcm"}));
  // A command-line value: the same names, the flag in the error.
  EXPECT_EQ(parse_enum(plant_clock_names(), "spin", "--plant-clock"), PlantClock::spin);
  EXPECT_EQ(error_of([] { parse_enum(transport_names(), "udp", "--transport"); }),
            "--transport: expected one of shm, lcm, got \"udp\"");
}

// `include: FILE` in a mapping (Config::with_include): the included file is the base, the including
// mapping's own keys override it, and each entry's errors name the file and line it was written at.
class ConfigInclude : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("hdd_include_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_ / "sub");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  Config section(const std::string& top) const {
    return Config::load_file(top).at("sec").with_include({"a", "b", "c"});
  }
  std::filesystem::path dir_;
};

TEST_F(ConfigInclude, TheIncludedFileIsTheBaseAndTheIncludingKeysOverrideIt) {
  const std::string base = write("sub/base.yaml", "a: 1\nb: 2\nc: 3\n");
  const std::string top = write("top.yaml", "name: t\nsec:\n  include: sub/base.yaml\n  b: 20\n");
  const Config s = section(top);
  EXPECT_EQ(s.number("a"), 1.0);
  EXPECT_EQ(s.number("b"), 20.0) << "the including file's key wins";
  EXPECT_EQ(s.number("c"), 3.0);
  EXPECT_FALSE(s.has("include"));
  // Each entry's errors name where it was written: a in the included file, b in the including one.
  EXPECT_EQ(error_of([&] { s.number("a", Range::closed(5, 6)); }),
            base + ":1: sec.a: expected a number in [5, 6], got 1");
  EXPECT_EQ(error_of([&] { s.number("b", Range::closed(5, 6)); }),
            top + ":4: sec.b: expected a number in [5, 6], got 20");
  // A mapping without include comes back as it is.
  EXPECT_EQ(
      Config::parse("sec: { a: 7 }\n", "plain.yaml").at("sec").with_include({"a"}).number("a"),
      7.0);
}

TEST_F(ConfigInclude, AChainOfIncludesOverridesInOrderOutermostLast) {
  write("sub/base.yaml", "a: 1\nb: 2\nc: 3\n");
  write("sub/mid.yaml", "include: base.yaml\na: 10\nb: 10\n");  // relative to its own folder
  const std::string top = write("top.yaml", "sec:\n  include: sub/mid.yaml\n  b: 100\n");
  const Config s = section(top);
  EXPECT_EQ(s.number("a"), 10.0);
  EXPECT_EQ(s.number("b"), 100.0);
  EXPECT_EQ(s.number("c"), 3.0);
}

TEST_F(ConfigInclude, ACycleIsRefusedNamingTheChain) {
  const std::string one = write("one.yaml", "include: two.yaml\n");
  const std::string two = write("two.yaml", "a: 1\ninclude: one.yaml\n");
  const std::string top = write("top.yaml", "sec:\n  include: one.yaml\n");
  const std::string msg = error_of([&] { section(top); });
  EXPECT_THAT(msg, HasSubstr(two + ":2: sec.include: include cycle: "));
  EXPECT_THAT(msg, HasSubstr(one + " -> " + two + " -> " + one +
                             "; expected a file that does not include itself"));
  const std::string self = write("self.yaml", "sec:\n  include: self.yaml\n");
  EXPECT_THAT(error_of([&] { section(self); }),
              HasSubstr(self + ":2: sec.include: include cycle: " + self + " -> " + self));
}

TEST_F(ConfigInclude, AMissingFileIsRefusedAtTheIncludingLine) {
  const std::string top = write("top.yaml", "name: t\nsec:\n  a: 1\n  include: none.yaml\n");
  EXPECT_EQ(
      error_of([&] { section(top); }),
      top + ":4: sec.include: cannot include the file it names: " + (dir_ / "none.yaml").string() +
          ": cannot open the file (No such file or directory)");
  const std::string listed = write("listed.yaml", "sec:\n  include: [a.yaml]\n");
  EXPECT_THAT(
      error_of([&] { section(listed); }),
      HasSubstr(listed +
                ":2: sec.include: expected the name of a YAML file to include, got a list"));
}

TEST_F(ConfigInclude, AKeyTheIncludedFileMayNotHaveIsRefusedAtItsLineNamingTheIncludingFile) {
  const std::string base = write("base.yaml", "a: 1\nbogus: 2\n");
  const std::string top = write("top.yaml", "sec:\n  include: base.yaml\n");
  EXPECT_EQ(error_of([&] { section(top); }),
            base +
                ":2: sec.bogus: unknown key; expected one of: a, b, c, include"
                " (in the file included by " +
                top + ":2: sec.include)");
}

}  // namespace
}  // namespace hddservo
