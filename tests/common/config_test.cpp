#include "common/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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
  const std::string msg = error_of([] { Config::parse("a: 1\nb: [1, 2\nc: 3\n", "plants/bad.yaml"); });
  EXPECT_THAT(msg, HasSubstr("plants/bad.yaml:"));
  EXPECT_THAT(msg, HasSubstr("malformed YAML"));
}

TEST(Config, MissingFileSaysSo) {
  const std::string msg = error_of([] { Config::load_file("/nonexistent/x.yaml"); });
  EXPECT_THAT(msg, HasSubstr("/nonexistent/x.yaml: cannot open the file"));
}

TEST(Config, OutOfRangeNamesKeyLineAndExpectation) {
  const Config c = Config::parse("plant:\n  modes:\n    - { zeta: 0.5 }\n    - { zeta: -0.2 }\n", "p.yaml");
  const std::string msg = error_of([&] { c.at("plant").at("modes").at(1).number("zeta", Range::closed(0, 1)); });
  EXPECT_EQ(msg, "p.yaml:4: plant.modes[1].zeta: expected a number in [0, 1], got -0.2");
}

TEST(Config, NonNumberIsRefusedWithItsText) {
  const Config c = Config::parse("kv: fast\n", "p.yaml");
  EXPECT_EQ(error_of([&] { c.number("kv", Range::positive()); }), "p.yaml:1: kv: expected a number > 0, got \"fast\"");
}

TEST(Config, NanIsRefused) {
  const Config c = Config::parse("kv: .nan\n", "p.yaml");
  EXPECT_THAT(error_of([&] { c.number("kv"); }), HasSubstr("kv: expected a number, got \".nan\""));
}

TEST(Config, MissingKeyIsNamed) {
  const Config c = Config::parse("a: 1\n", "s.yaml");
  EXPECT_THAT(error_of([&] { c.number("sample_time_s"); }), HasSubstr("missing required key 'sample_time_s'"));
}

TEST(Config, UnknownKeyIsRefusedWithTheKnownOnes) {
  const Config c = Config::parse("kp: 1\nkd_typo: 2\n", "ctl.yaml");
  const std::string msg = error_of([&] { c.expect_only({"kp", "kd"}); });
  EXPECT_EQ(msg, "ctl.yaml:2: kd_typo: unknown key; expected one of: kp, kd");
}

TEST(Config, ChoiceListsTheAllowedValues) {
  const Config c = Config::parse("law: fuzzy\n", "ctl.yaml");
  EXPECT_EQ(error_of([&] { c.choice("law", {"pd_lead", "cnf"}); }),
            "ctl.yaml:1: law: expected one of pd_lead, cnf, got \"fuzzy\"");
}

TEST(Config, IntegerRange) {
  const Config c = Config::parse("n: 7\nm: 2.5\n", "x.yaml");
  EXPECT_EQ(c.integer("n", 1, 10), 7);
  EXPECT_THAT(error_of([&] { c.integer("n", 1, 4); }), HasSubstr("n: expected a whole number in [1, 4], got 7"));
  EXPECT_THAT(error_of([&] { c.integer("m", 1, 4); }), HasSubstr("got \"2.5\""));
}

TEST(Config, FallbacksApplyOnlyWhenAbsent) {
  const Config c = Config::parse("a: 2\n", "x.yaml");
  EXPECT_EQ(c.number("a", 5.0, Range{}), 2.0);
  EXPECT_EQ(c.number("b", 5.0, Range{}), 5.0);
  EXPECT_EQ(c.string("s", "dflt"), "dflt");
  EXPECT_TRUE(c.boolean("flag", true));
}

}  // namespace
}  // namespace hddservo
