#pragma once
// Progress of long offline work (`sim --cases`, the reproductions): on a terminal a bar redrawn in
// place with the ETA; otherwise (a log, a pipe, CI) a plain line at the start, at most every
// `line_interval_s` and at the end, so a log shows the work is alive without filling up.
// ETA = elapsed * (total - done) / done: the mean rate so far. Not for real-time loops.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>

namespace hddservo {

class Progress {
 public:
  using Clock = std::function<double()>;  // seconds, monotonic
  using LineSink = std::function<void(const std::string&)>;

  // `what` names the work ("IEEJ cases"). With tty unset it is isatty(out). Plain lines go to
  // `lines` (default: spdlog::info, i.e. the process's log format) .
  Progress(std::string what, int64_t total, std::FILE* out = stderr, int tty = -1, Clock clock = {},
           LineSink lines = {}, double line_interval_s = 10.0);
  ~Progress();

  // `done` items finished; `note` says what the last one gave ("case 7: 9.41 % TP").
  void update(int64_t done, const std::string& note = "");
  void finish();  // ends the bar's line; prints the final plain line if not yet printed

  // "1:05" (m:ss) or "1:02:03" (h:mm:ss), for the ETA and elapsed time.
  static std::string clock_text(double seconds);

 private:
  std::string what_;
  int64_t total_, done_ = 0;
  std::FILE* out_;
  bool tty_;
  Clock clock_;
  LineSink lines_;
  double interval_s_, start_s_, last_line_s_ = -1e300;
  bool finished_ = false, bar_drawn_ = false;
};

}  // namespace hddservo
