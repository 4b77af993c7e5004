#pragma once
// The record of a live run's controller misses, and what `servo sim --controller-misses-from`
// replays from it (docs/timing.md, "Controller misses and emulator stalls").
//
// What decides the closed loop when the controller is late, beyond the plant, the law and the
// disturbances (which are deterministic):
//   - when the plant took each answer and from which tick on it was in force (plant/plant_node.hpp:
//     tick j applies the newest control in force, its u, its prediction u_ahead for j, or holds);
//   - which ticks' positions the plant published to the controller (the overdue ticks of a late
//     answer on a shared CPU run at once and only the newest is published);
//   - which received positions the controller answered (controller/controller_node.hpp: after a
//     backlog it answers the newest and tells the law how many it superseded).
// Everything regular is implied: the answer to s was taken after the plant published s and was in
// force from tick s+1; every tick was published; every received position was answered. The record
// lists only the exceptions, so a run that met every deadline has an empty one. Positions travel
// FIFO from the plant to the controller, so the superseded positions of an answer to s are the
// published ones just before s.
//
// It has two halves, each written by the process that saw it after its loop ended, beside the
// launch's summary.json: DIR/controller_misses.plant.json and
// DIR/controller_misses.controller.json. In the loop the recorders only append into buffers
// allocated at construction (no allocation, lock, log or I/O); a full buffer is counted, and the
// half says it is incomplete.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "plant/plant_node.hpp"

namespace hddservo::scenario {

struct ScenarioSpec;

// A control the plant did not take the regular way (taken after s, in force from s+1).
struct IrregularControl {
  int64_t seq = 0;              // the sample it answers
  int64_t delivered_after = 0;  // the plant's last published sample when it took the control
  int64_t in_force_at = -1;     // the first tick with it (or a newer one) in force; -1: never
  plant::ControlVerdict verdict = plant::ControlVerdict::accepted;
};

// An answer of the controller that superseded received positions.
struct SupersededAnswer {
  int64_t seq = 0;         // the sample it answered
  int64_t superseded = 0;  // received positions it superseded (>= 1)
};

struct ControllerMissRecord {
  std::string scenario;
  uint64_t seed = 0;
  int64_t samples = 0;
  std::vector<std::pair<int64_t, int64_t>> unpublished;  // [first tick, length], sorted, apart
  std::vector<IrregularControl> controls;                // by seq, increasing
  std::vector<SupersededAnswer> superseded;              // by seq, increasing
  std::string source;                                    // the summary it was read for
};

// The plant's half, in the loop. Real-time safe after construction.
class PlantMissRecorder {
 public:
  explicit PlantMissRecorder(size_t capacity = 65536);
  // The node gave `verdict` to a control answering `seq` while `last_published` was its last
  // published sample.
  void on_control(int64_t seq, int64_t last_published, plant::ControlVerdict verdict) noexcept;
  // Tick j ran; `in_force` is the node's in_force().seq after it; `published`: its position went to
  // the controller (false: only into the truth).
  void after_tick(int64_t j, int64_t in_force, bool published) noexcept;
  int64_t lost() const noexcept { return lost_; }
  // After the loop: the controls still waiting are never in force. Not real-time.
  ControllerMissRecord finish(const ScenarioSpec& spec);

 private:
  void add(const IrregularControl& c) noexcept;
  struct Awaiting {
    int64_t seq, delivered_after;
  };
  static constexpr size_t kMaxAwaiting = 16;  // the node keeps at most kMaxPending
  Awaiting awaiting_[kMaxAwaiting]{};
  size_t n_awaiting_ = 0;
  std::vector<IrregularControl> controls_;
  std::vector<std::pair<int64_t, int64_t>> unpublished_;
  int64_t lost_ = 0;
};

// The controller's half, in the loop. Real-time safe after construction.
class ControllerMissRecorder {
 public:
  explicit ControllerMissRecorder(size_t capacity = 65536);
  // The node answered `seq`; `superseded_total` is its counts().superseded after the answer.
  void on_answer(int64_t seq, int64_t superseded_total) noexcept;
  int64_t lost() const noexcept { return lost_; }
  const std::vector<SupersededAnswer>& answers() const noexcept { return answers_; }

 private:
  std::vector<SupersededAnswer> answers_;
  int64_t counted_ = 0;
  int64_t lost_ = 0;
};

inline constexpr const char* kPlantMissesFile = "controller_misses.plant.json";
inline constexpr const char* kControllerMissesFile = "controller_misses.controller.json";

// The halves as written (not real-time). `complete` is false when entries were lost or the loop
// did not reach the run's end; the reader refuses such a half.
void write_plant_misses(const std::string& path, const ControllerMissRecord& r, int64_t lost,
                        bool ran_to_end);
void write_controller_misses(const std::string& path, const ScenarioSpec& spec,
                             const std::vector<SupersededAnswer>& answers, int64_t lost);

// The record beside a launch's summary.json, checked for a replay of `spec`: both halves present,
// of this scenario, seed and number of samples, complete, well-formed (entries inside the run, in
// order). Throws std::runtime_error naming the file, the field and what was expected.
ControllerMissRecord read_controller_misses(const std::string& summary_path,
                                            const ScenarioSpec& spec);
// The same checks on the two halves' text (for tests); `plant_name`/`controller_name` name them in
// errors.
ControllerMissRecord parse_controller_misses(const std::string& plant_text,
                                             const std::string& plant_name,
                                             const std::string& controller_text,
                                             const std::string& controller_name,
                                             const ScenarioSpec& spec);

const char* verdict_name(plant::ControlVerdict v) noexcept;

}  // namespace hddservo::scenario
