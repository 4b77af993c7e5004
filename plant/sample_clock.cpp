#include "plant/sample_clock.hpp"

#include <cstdio>

namespace hddservo::plant {

void EmulatorStallRecord::add(const EmulatorStall& stall) noexcept {
  ++count;
  total_ns += stall.wall_ns;
  max_ns = std::max(max_ns, stall.wall_ns);
  // Insertion into the longest-first list; a stall shorter than all kLongest kept is counted only.
  int at = n_longest;
  while (at > 0 && longest[static_cast<size_t>(at - 1)].wall_ns < stall.wall_ns) --at;
  if (at >= kLongest) return;
  for (int i = std::min(n_longest, kLongest - 1); i > at; --i)
    longest[static_cast<size_t>(i)] = longest[static_cast<size_t>(i - 1)];
  longest[static_cast<size_t>(at)] = stall;
  n_longest = std::min(n_longest + 1, kLongest);
}

std::string stall_report_json(const EmulatorStallRecord& r) {
  auto seconds = [](int64_t ns) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(ns) * 1e-9);
    return std::string(buf);
  };
  std::string j = "{\"emulator_stalls\": " + std::to_string(r.count) +
                  ", \"emulator_stall_wall_s\": " + seconds(r.total_ns) +
                  ", \"emulator_stall_max_s\": " + seconds(r.max_ns) +
                  ", \"emulator_stall_longest\": [";
  for (int i = 0; i < r.n_longest; ++i) {
    const EmulatorStall& s = r.longest[static_cast<size_t>(i)];
    j += std::string(i > 0 ? ", " : "") + "{\"seq\": " + std::to_string(s.seq) +
         ", \"wall_s\": " + seconds(s.wall_ns) + "}";
  }
  return j + "]}";
}

int64_t SampleClock::last_due(int64_t k, int64_t woke_ns, int64_t answer_arrival_ns,
                              int64_t last_sample) const noexcept {
  if (answer_arrival_ns <= tick_ns(k))
    return std::min(k, last_sample);  // in time (or nothing to answer)
  // The controller's misses: the ticks t_j < arrival (it had not answered k-1 by then), up to the
  // wake-up.
  const int64_t until_ns =
      answer_arrival_ns == kNoArrival ? woke_ns : std::min(answer_arrival_ns - 1, woke_ns);
  const int64_t j = k + (until_ns - tick_ns(k)) / period_ns_;
  return std::clamp(j, k, std::max(k, last_sample));
}

bool SampleClock::hold_over(int64_t k, int64_t woke_ns, int64_t held_ns) noexcept {
  if (woke_ns - tick_ns(k) < period_ns_ || held_ns < period_ns_) return false;
  start_ns_ += held_ns;  // the world stood still while the plant was held
  stalls_.add({k, held_ns});
  return true;
}

bool SampleClock::settle(int64_t m, int64_t published_ns, int64_t answer_arrival_ns) noexcept {
  const int64_t t_m = tick_ns(m);
  // When the plant could have published y_m: at t_m, or once a late answer had come (on a shared
  // CPU the controller's lateness is the plant's wait); an answer that never came leaves t_m.
  const int64_t could_ns = answer_arrival_ns == kNoArrival ? t_m : std::max(t_m, answer_arrival_ns);
  if (published_ns - could_ns < period_ns_) return false;
  const int64_t wall_ns = published_ns - t_m;
  start_ns_ += wall_ns;  // t_{m+1} = published + T'
  stalls_.add({m, wall_ns});
  return true;
}

}  // namespace hddservo::plant
