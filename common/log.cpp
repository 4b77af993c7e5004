#include "common/log.hpp"

#include <spdlog/sinks/stdout_sinks.h>

#include <stdexcept>

namespace hddservo::log {

const std::vector<std::string>& level_names() {
  static const std::vector<std::string> names = {"trace", "debug", "info", "warn", "error", "off"};
  return names;
}

spdlog::level::level_enum parse_level(const std::string& name) {
  static const spdlog::level::level_enum levels[] = {spdlog::level::trace, spdlog::level::debug,
                                                     spdlog::level::info,  spdlog::level::warn,
                                                     spdlog::level::err,   spdlog::level::off};
  const auto& names = level_names();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return levels[i];
  std::string all;
  for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
  throw std::invalid_argument("--log-level: expected one of " + all + "; got '" + name + "'");
}

std::shared_ptr<spdlog::logger> setup(const std::string& process, const std::string& level,
                                      spdlog::sink_ptr sink) {
  const spdlog::level::level_enum lvl = parse_level(level);
  if (!sink) sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(process, sink);
  logger->set_pattern(kPattern);
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
  return logger;
}

}  // namespace hddservo::log
