#include "common/progress.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace hddservo {

Progress::Progress(std::string what, int64_t total, std::FILE* out, int tty, Clock clock,
                   LineSink lines, double line_interval_s)
    : what_(std::move(what)),
      total_(std::max<int64_t>(total, 1)),
      out_(out),
      tty_(tty < 0 ? (out != nullptr && isatty(fileno(out)) == 1) : tty != 0),
      clock_(clock ? std::move(clock) : Clock([] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
            .count();
      })),
      lines_(lines ? std::move(lines)
                   : LineSink([](const std::string& s) { spdlog::info("{}", s); })),
      interval_s_(line_interval_s),
      start_s_(clock_()) {}

Progress::~Progress() { finish(); }

std::string Progress::clock_text(double seconds) {
  const auto s = static_cast<int64_t>(std::llround(std::max(seconds, 0.0)));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", static_cast<long long>(s / 3600),
                  static_cast<long long>(s / 60 % 60), static_cast<long long>(s % 60));
  else
    std::snprintf(buf, sizeof buf, "%lld:%02lld", static_cast<long long>(s / 60),
                  static_cast<long long>(s % 60));
  return buf;
}

void Progress::update(int64_t done, const std::string& note) {
  done_ = std::clamp<int64_t>(done, 0, total_);
  const double now = clock_(), elapsed = now - start_s_;
  const double fraction = static_cast<double>(done_) / static_cast<double>(total_);
  const std::string eta =
      done_ > 0
          ? clock_text(elapsed * static_cast<double>(total_ - done_) / static_cast<double>(done_))
          : "?";
  char counts[96];
  std::snprintf(counts, sizeof counts, "%lld/%lld %3.0f%%, elapsed %s, ETA %s",
                static_cast<long long>(done_), static_cast<long long>(total_), 100.0 * fraction,
                clock_text(elapsed).c_str(), eta.c_str());
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::floor(fraction * kWidth));
    const std::string bar = std::string(static_cast<size_t>(filled), '#') +
                            std::string(static_cast<size_t>(kWidth - filled), '.');
    // \r and clear-to-end-of-line (ESC [ K) redraw the bar in place.
    std::fprintf(out_, "\r%s [%s] %s%s%s\x1b[K", what_.c_str(), bar.c_str(), counts,
                 note.empty() ? "" : ": ", note.c_str());
    std::fflush(out_);
    bar_drawn_ = true;
    return;
  }
  if (now - last_line_s_ >= interval_s_ || done_ == total_) {
    lines_(what_ + ": " + counts + (note.empty() ? "" : ": " + note));
    last_line_s_ = now;
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (tty_ && bar_drawn_) {
    std::fprintf(out_, "\n");
    std::fflush(out_);
  }
}

}  // namespace hddservo
