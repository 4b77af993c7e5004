#pragma once
// The reference generator's node: seek admission and reference streaming, with no transport, clock
// or file I/O. It has two sides, used from two threads (the streamer's SPSC hand-off joins them):
//
// Non-real-time side, on_seek(): a seek request is checked (finite target inside the stroke
// [0, last_track], a free slot), planned by the planner into a preallocated slot (planning
// allocates: never on the real-time side) and handed over; it starts at its start sample, or at the
// first sample not yet streamed when that one has passed. The decision says why in words a user can
// act on.
//
// Real-time side: start_streaming() sends r_0 .. r_lead; on_position(y_k) refills up to k + lead
// when less than lead/2 is left, so the controller always has at least lead/2 samples in hand. A
// moving profile goes out one sample per run; a run of samples holding the same target goes out as
// one run (ReferenceRun.last_seq), which keeps the traffic down while track following. After a
// stall (y_k far beyond what was streamed) the samples already past are not streamed: streaming
// resumes at k. Positions are accepted from the plant's sender id only, with a seq that fits the
// sample clock's window (common/seq_window.hpp); others are counted and ignored.
#include <atomic>
#include <cstdint>
#include <string>

#include "common/loop_signals.hpp"
#include "common/plant_design.hpp"
#include "common/seq_window.hpp"
#include "refgen/planner.hpp"
#include "refgen/streamer.hpp"

namespace hddservo::refgen {

struct RefgenNodeConfig {
  int64_t samples = 0;            // the run's length
  double initial_position = 0.0;  // [output unit]
  int64_t lead = 64;              // how far ahead of the plant to stream [samples]
  int64_t period_ns = 0;          // T' (0: lockstep)
  int32_t plant_id = kPlant, sender_id = kRefgen;
  int64_t window_slack = 64;
  uint64_t launch_key =
      0;  // the launch's key (common/launch_key.hpp): stamped on every run, checked on positions
};

struct SeekDecision {
  bool accepted = false;
  int64_t start_seq = -1;  // the sample the accepted seek starts at
  int64_t samples = 0;     // its profile length
  double from = 0.0;
  std::string text;  // accepted: what was planned; refused: why
};

struct RefgenNodeCounts {
  std::atomic<int64_t> positions{0};  // positions accepted
  std::atomic<int64_t> wrong_sender{0}, old{0}, future{0},
      bad_key{0};  // positions refused, by cause
  std::atomic<int64_t> resumed_after_stall{
      0};  // samples not streamed because they had already passed
  std::atomic<int64_t> runs_sent{0};
  std::atomic<int64_t> seeks_accepted{0}, seeks_refused{0};
};

// An empty string when `target` is a reachable position of `plant`, otherwise why not.
std::string check_seek_target(const PlantInfo& plant, double target);

// The counts in words, for the refgen's "stopped" event (not real-time: it allocates).
std::string describe(const RefgenNodeCounts& c);

class RefgenNode {
 public:
  RefgenNode(const SeekPlanner& planner, const PlantInfo& plant, const RefgenNodeConfig& config);

  // Non-real-time side.
  SeekDecision on_seek(const SeekRequest& request);

  // Real-time side. `emit(const ReferenceRun&)` sends one run.
  template <typename Emit>
  void start_streaming(Emit&& emit) noexcept {
    stream_to(config_.lead, emit);
  }
  template <typename Emit>
  bool on_position(const MeasuredPosition& y, int64_t now_ns, Emit&& emit) noexcept {
    if (y.sender_id != config_.plant_id) return refuse(counts_.wrong_sender);
    if (y.launch_key != config_.launch_key) return refuse(counts_.bad_key);
    switch (window_.check(y.seq, now_ns)) {
      case SeqWindow::Fit::old:
        return refuse(counts_.old);
      case SeqWindow::Fit::future:
        return refuse(counts_.future);
      case SeqWindow::Fit::ok:
        break;
    }
    window_.accept(y.seq, now_ns);
    counts_.positions.fetch_add(1, std::memory_order_relaxed);
    const int64_t k = y.seq;
    if (next_ < k) {
      counts_.resumed_after_stall.fetch_add(k - next_, std::memory_order_relaxed);
      next_ = k;
    }
    if (next_ <= k + config_.lead / 2) stream_to(k + config_.lead, emit);
    return true;
  }

  // The first sample not streamed yet (read by the non-real-time side to place a new seek).
  int64_t next_unstreamed() const { return next_unstreamed_.load(std::memory_order_acquire); }
  const RefgenNodeCounts& counts() const { return counts_; }
  const SeekPlanner& planner() const { return planner_; }

 private:
  bool refuse(std::atomic<int64_t>& count) noexcept {
    count.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  // Streams r_next .. r_last as runs.
  template <typename Emit>
  void stream_to(int64_t last, Emit& emit) noexcept {
    while (next_ <= last) {
      run_.seq = next_;
      run_.last_seq = next_;
      run_.ref = streamer_.reference(next_);
      run_.launch_key = config_.launch_key;
      ++next_;
      if (!run_.ref.seeking) {
        while (next_ <= last) {
          const Reference h = streamer_.reference(next_);
          // reference(seq) is idempotent for a repeated seq: the sample that ends the run is
          // streamed again as the head of the next run.
          if (h.seeking || h.seek_id != run_.ref.seek_id || h.position != run_.ref.position ||
              h.feedforward != 0.0)
            break;
          run_.last_seq = next_++;
        }
      }
      emit(static_cast<const ReferenceRun&>(run_));
      counts_.runs_sent.fetch_add(1, std::memory_order_relaxed);
    }
    next_unstreamed_.store(next_, std::memory_order_release);
  }

  const SeekPlanner& planner_;
  PlantInfo plant_;
  RefgenNodeConfig config_;
  ReferenceStreamer streamer_;
  SeqWindow window_;
  ReferenceRun run_;
  int64_t next_ = 0;
  std::atomic<int64_t> next_unstreamed_{0};
  RefgenNodeCounts counts_;
};

}  // namespace hddservo::refgen
