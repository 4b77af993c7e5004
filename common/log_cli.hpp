#pragma once
// The --log-level option every main offers, one line before CLI11_PARSE:
//   std::string log_level = "info";
//   hddservo::log::add_level_option(app, log_level);
//   CLI11_PARSE(app, argc, argv);
//   hddservo::log::setup("plant", log_level);   // common/log.hpp: one format in every process
// A bad level is refused by CLI11 with the accepted names (exit code 105 after the message).
#include <CLI/CLI.hpp>
#include <string>

#include "common/log.hpp"

namespace hddservo::log {

inline CLI::Option* add_level_option(CLI::App& app, std::string& level) {
  std::string names;
  for (const auto& n : level_names()) names += (names.empty() ? "" : "|") + n;
  return app.add_option("--log-level", level, "log level: " + names + " (default " + level + ")")
      ->check(CLI::IsMember(level_names()));
}

}  // namespace hddservo::log
