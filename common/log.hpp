#pragma once
// One logging setup for every non-real-time log of the project (spdlog): a timestamp to the
// millisecond, the process, the level, the text, one format everywhere:
//   2026-12-15 14:21:56.123 [sim] [info] wrote out/sim/summary.json
// A real-time loop never logs (it keeps counters; its non-real-time side logs them).
#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <vector>

namespace hddservo::log {

inline constexpr const char* kPattern = "%Y-%m-%d %H:%M:%S.%e [%n] [%l] %v";

// The names --log-level accepts, most verbose first: trace, debug, info, warn, error, off.
const std::vector<std::string>& level_names();

// Throws std::invalid_argument("--log-level: expected one of trace, debug, ...; got X").
spdlog::level::level_enum parse_level(const std::string& name);

// Makes a logger named `process` the default (spdlog::info(...) etc.), writing to stderr (or to
// `sink`, for tests) with kPattern, at `level`. Returns it. Call once at start-up, before any
// real-time thread.
std::shared_ptr<spdlog::logger> setup(const std::string& process, const std::string& level = "info",
                                      spdlog::sink_ptr sink = nullptr);

}  // namespace hddservo::log
