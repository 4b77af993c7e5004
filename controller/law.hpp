#pragma once
// The control-law interface, after ros2_control's contract:
//   configure  - the factory: load parameters, check them, design filters and gains, allocate;
//   reset      - activate: clear state for a head at rest at a known position;
//   update     - one sample, real-time safe: no allocation, no lock, no log, no throw; returns a
//   status.
// A law sees the plant only as the configuration-time design model (common/plant_design.hpp) and,
// at run time, through its input: the measurement y_k (and, for full-state studies, a state
// measurement).
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>

#include "common/config.hpp"
#include "common/loop_signals.hpp"
#include "common/plant_design.hpp"
#include "common/reference.hpp"

namespace hddservo::controller {

using hddservo::ControlOutput;
using hddservo::kMaxAhead;
using hddservo::kMaxSubsteps;
using hddservo::LawMode;
using hddservo::Reference;

// A full-state sensor: position and velocity measured without noise. Only simulation studies supply
// one (the CNF paper's "true velocity" comparison); a drive measures the position alone.
struct StateMeasurement {
  double position = 0.0;  // [output unit]
  double velocity = 0.0;  // [output unit / s]
};

struct ControlInput {
  int64_t seq = 0;        // sample index k
  double measured = 0.0;  // y_k with sensor noise [output unit]
  Reference reference;    // r_k (the last one held if reference_missing)
  bool reference_missing = false;
  // r_{k+1} .. r_{k+ahead_count}: the references already streamed for the next samples
  // (caller-owned; ahead_count may be 0), for a law's control-ahead prediction.
  const Reference* ahead = nullptr;
  int ahead_count = 0;
  // Samples skipped since the previous update (a stalled controller answers the newest sample): the
  // law keeps its state coherent across them. 0 in normal operation. Every gap is the controller's
  // miss: the live plant never skips a sample (an emulator stall dilates time,
  // plant/sample_clock.hpp) and runs every period of the gap, with the last answer's control-ahead
  // predictions for the periods they cover, then the last input held (plant_node.hpp), whether the
  // gap's positions reached the controller or not. How each law goes through it:
  //   pd_lead, ieej_baseline: their state is a filter on the error; it continues from the last
  //     answered sample, as a drive's compensator does over a missed servo sector (pd_lead's
  //     prediction estimator is run on through the gap with the inputs the plant applied:
  //     pd_lead.hpp);
  //   ptos, cnf (velocity estimator (47)): the position change over the gap is spread over its
  //     n + 1 periods, so the velocity estimate sees the mean per-period change, not an n + 1 times
  //     larger step;
  //   smc, fssmc (estimator on model (2)), two_dof (Kalman predictor) and state_space's predictor:
  //     the estimator is propagated open loop through the gap with the inputs the plant applied
  //     (the predictions, then the last of them held), at most kMaxCatchUp samples; the
  //     measurement corrects the rest.
  int64_t skipped = 0;
  // Optional full-state measurement (nullptr: none); laws configured for full-state feedback use
  // it.
  const StateMeasurement* state = nullptr;
  // false: nobody reads this answer's control-ahead predictions (the controller node sends none,
  // ControllerNodeConfig::send_predictions), so a law may skip computing them. They are made on
  // copies of the law's state, so u_k is the same either way.
  bool predictions_wanted = true;
};

inline constexpr int64_t kMaxCatchUp =
    256;  // samples an estimator is propagated through a gap, at most

// How many periods of a gap of `skipped` samples a law catching up runs: every one, since the plant
// ran them all (ControlInput::skipped: u_ahead[0..n_ahead) of the last answer, then its last input
// held), at most kMaxCatchUp; past that the measurement corrects the estimate alone.
//   periods = min(skipped, kMaxCatchUp)
inline int64_t periods_the_plant_ran(int64_t skipped) noexcept {
  return std::min(skipped, kMaxCatchUp);
}

enum class UpdateStatus : int8_t { ok = 0, bad_input = 1, diverged = 2 };

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  virtual std::string name() const = 0;
  // Activate: the head is at rest at `position` [output unit].
  virtual void reset(double position) = 0;
  // One sample: measured y_k and reference r_k in, u_k out. Must not allocate, lock, log or throw.
  virtual UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept = 0;
};

// Everything a law may use to design itself at configure time: a copy of the plant's facts and
// linear design model, never the running plant.
struct LawContext {
  explicit LawContext(PlantDesignModel design) : model(std::move(design)), plant(model.info) {}
  LawContext(const LawContext&) = delete;  // `plant` refers into `model`
  LawContext& operator=(const LawContext&) = delete;
  const PlantDesignModel model;
  const PlantInfo& plant;  // = model.info
  // The nominal plant when `model` is one of its variation cases (`servo sim --cases`), else null:
  // for a design that must be made once, on the nominal, whatever case it runs on (run-out
  // compensation's learning filter, controller/runout_compensator.hpp).
  const PlantDesignModel* nominal = nullptr;
};

// Builds the law a controller YAML describes ("law: pd_lead | ptos | cnf | smc | fssmc |
// ieej_baseline | two_dof"). A controller YAML's `law:` (docs/law_files.md): the kinds the factory
// builds, named once.
enum class LawKind { pd_lead, ieej_baseline, smc, fssmc, ptos, cnf, two_dof, state_space, plugin };
const EnumNames<LawKind>& law_kind_names();
// The controller YAML's law: key, read through law_kind_names() (an unknown law fails at its line).
LawKind law_kind(const Config& law_config);

std::unique_ptr<ControlLaw> make_law(const Config& law_config, const LawContext& context);

}  // namespace hddservo::controller
