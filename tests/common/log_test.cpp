// common/log: one format (timestamp to the ms, process, level, text) and --log-level filtering.
#include "common/log.hpp"
#include "common/log_cli.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <regex>
#include <sstream>

namespace hddservo {
namespace {

TEST(Log, OneFormatWithTimestampProcessAndLevel) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  log::setup("sim", "info", sink);
  spdlog::info("wrote {}", "out/sim/summary.json");
  spdlog::warn("case {} did not settle", 7);
  spdlog::debug("not shown at info");
  const std::regex line(
      R"(\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2}\.\d{3} \[sim\] \[(info|warning)\] .*)");
  std::istringstream lines(out.str());
  std::vector<std::string> got;
  for (std::string l; std::getline(lines, l);) {
    EXPECT_TRUE(std::regex_match(l, line)) << l;
    got.push_back(l);
  }
  ASSERT_EQ(got.size(), 2u) << out.str();
  EXPECT_NE(got[0].find("[info] wrote out/sim/summary.json"), std::string::npos);
  EXPECT_NE(got[1].find("[warning] case 7 did not settle"), std::string::npos);
}

TEST(Log, LevelFilters) {
  std::ostringstream out;
  log::setup("replay", "error", std::make_shared<spdlog::sinks::ostream_sink_mt>(out));
  spdlog::warn("hidden");
  spdlog::error("shown");
  EXPECT_EQ(out.str().find("hidden"), std::string::npos);
  EXPECT_NE(out.str().find("[replay] [error] shown"), std::string::npos);
  log::setup("replay", "trace", std::make_shared<spdlog::sinks::ostream_sink_mt>(out));
  spdlog::trace("now shown");
  EXPECT_NE(out.str().find("[trace] now shown"), std::string::npos);
}

TEST(Log, BadLevelNamesTheOptionAndTheChoices) {
  try {
    log::parse_level("verbose");
    FAIL() << "an unknown level must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(
        e.what(),
        "--log-level: expected one of trace, debug, info, warn, error, off; got 'verbose'");
  }
  EXPECT_EQ(log::parse_level("warn"), spdlog::level::warn);
  EXPECT_EQ(log::parse_level("off"), spdlog::level::off);
}

// The one-line --log-level option of the mains (common/log_cli.hpp): parsed into the string setup()
// takes, default kept when absent, an unknown level refused by the parser naming the option.
TEST(Log, LevelOptionParsesAndRefuses) {
  auto parse = [](std::vector<std::string> args, std::string& level) {
    CLI::App app{"test"};
    log::add_level_option(app, level);
    std::reverse(args.begin(), args.end());  // CLI11 takes the arguments in reverse order
    app.parse(args);
  };
  std::string level = "info";
  parse({}, level);
  EXPECT_EQ(level, "info");
  parse({"--log-level", "debug"}, level);
  EXPECT_EQ(level, "debug");
  EXPECT_EQ(log::parse_level(level), spdlog::level::debug);
  std::string bad = "info";
  try {
    parse({"--log-level", "loud"}, bad);
    FAIL() << "an unknown level must be refused";
  } catch (const CLI::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("--log-level"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hddservo
