#include "common/config.hpp"
#include "common/format.hpp"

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

// Range limits: just inside, on and just outside each bound (closed and open), NaN and both infinities.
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
  EXPECT_EQ(error_of([&] { c.number("x", Range::non_negative()); }), "r.yaml:1: x: expected a number >= 0, got \"-.inf\"");
  const Config o = Config::parse("x: 0\n", "r.yaml");
  EXPECT_EQ(error_of([&] { o.number("x", Range::positive()); }), "r.yaml:1: x: expected a number > 0, got 0");
  EXPECT_EQ(error_of([&] { o.number("x", Range{1e-7, 1.0}); }), "r.yaml:1: x: expected a number in [1e-07, 1], got 0");
}

TEST(Config, IntegerBoundsInsideOnAndOutside) {
  const Config c = Config::parse("lo: 1\nhi: 4\nbelow: 0\nabove: 5\nneg: -1\n", "i.yaml");
  EXPECT_EQ(c.integer("lo", 1, 4), 1);
  EXPECT_EQ(c.integer("hi", 1, 4), 4);
  EXPECT_THAT(error_of([&] { c.integer("below", 1, 4); }), HasSubstr("below: expected a whole number in [1, 4], got 0"));
  EXPECT_THAT(error_of([&] { c.integer("above", 1, 4); }), HasSubstr("above: expected a whole number in [1, 4], got 5"));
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
  EXPECT_EQ(error_of([&] { c.number("x", Range::closed(0.0, 1.0)); }), "r.yaml:1: x: expected a number in [0, 1], got 1.0000001");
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
