#pragma once
// Which sample indices a receiver can believe. Samples come from one clock (the plant's, t_k = t_0
// + k T'), and no message arrives before it was sent, so arrival_ns - seq T' >= t_0 for every
// honest message. The window keeps the smallest such offset seen (t_0 plus the least transport
// latency) and accepts a seq only up to (now - offset) / T' + slack: however long a stall or
// however many messages were dropped, an honest seq fits, while a rogue or corrupt far-future one
// (which would make every honest message after it look old) does not. A seq at or below the last
// accepted one is old (or a duplicate). In lockstep (period 0) time says nothing, and the window is
// last + 1 .. last + slack. Before anything is accepted, seq must be in [0, first_max]. Pure
// arithmetic: real-time safe.
#include <algorithm>
#include <cstdint>

namespace hddservo {

class SeqWindow {
 public:
  enum class Fit : int8_t { ok = 0, old = 1, future = 2 };

  // period_ns: the sample period T' on the wall clock (0: lockstep); slack: samples of tolerance
  // for jitter between the sender's clock and the receiver's arrival time; first_max: the largest
  // seq a first message may carry.
  SeqWindow(int64_t period_ns, int64_t slack, int64_t first_max)
      : period_ns_(period_ns), slack_(slack), first_max_(first_max) {}

  Fit check(int64_t seq, int64_t now_ns) const noexcept {
    if (seq < 0 || (last_ >= 0 && seq <= last_)) return Fit::old;
    if (last_ < 0) return seq > first_max_ ? Fit::future : Fit::ok;
    if (period_ns_ <= 0) return seq - last_ > slack_ ? Fit::future : Fit::ok;
    return seq > (now_ns - offset_ns_) / period_ns_ + slack_ ? Fit::future : Fit::ok;
  }
  void accept(int64_t seq, int64_t now_ns) noexcept {
    if (period_ns_ > 0) {
      const int64_t offset = now_ns - seq * period_ns_;
      offset_ns_ = last_ < 0 ? offset : std::min(offset_ns_, offset);
    }
    last_ = seq;
  }
  int64_t last() const noexcept { return last_; }

 private:
  int64_t period_ns_, slack_, first_max_;
  int64_t last_ = -1, offset_ns_ = 0;
};

}  // namespace hddservo
