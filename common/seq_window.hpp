#pragma once
// Which sample indices a receiver can believe. Samples come from one clock (the plant's), so the next
// honest seq is the last accepted one plus the periods that have passed since it arrived (more after a
// stall, never many more). A seq at or below the last accepted one is old (or a duplicate); one beyond
// last + elapsed / T' + slack is from the future: a rogue or corrupt message, which must not become the
// newest (it would make every honest message after it look old). In lockstep (period 0) time says
// nothing, and the window is last + 1 .. last + slack. Before anything is accepted, seq must be in
// [0, first_max]. Pure arithmetic: real-time safe.
#include <cstdint>

namespace hddservo {

class SeqWindow {
 public:
  enum class Fit : int8_t { ok = 0, old = 1, future = 2 };

  // period_ns: the sample period T' on the wall clock (0: lockstep); slack: samples of tolerance for
  // jitter between the sender's clock and the receiver's arrival time; first_max: the largest seq a
  // first message may carry.
  SeqWindow(int64_t period_ns, int64_t slack, int64_t first_max)
      : period_ns_(period_ns), slack_(slack), first_max_(first_max) {}

  Fit check(int64_t seq, int64_t now_ns) const noexcept {
    if (last_ < 0) return seq < 0 ? Fit::old : (seq > first_max_ ? Fit::future : Fit::ok);
    if (seq <= last_) return Fit::old;
    const int64_t elapsed = period_ns_ > 0 && now_ns > last_ns_ ? (now_ns - last_ns_) / period_ns_ : 0;
    return seq - last_ > 1 + elapsed + slack_ ? Fit::future : Fit::ok;
  }
  void accept(int64_t seq, int64_t now_ns) noexcept {
    last_ = seq;
    last_ns_ = now_ns;
  }
  int64_t last() const noexcept { return last_; }

 private:
  int64_t period_ns_, slack_, first_max_;
  int64_t last_ = -1, last_ns_ = 0;
};

}  // namespace hddservo
