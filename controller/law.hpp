#pragma once
// The control-law interface, after ros2_control's contract:
//   configure  - the factory: load parameters, check them, design filters and gains, allocate;
//   reset      - activate: clear state for a head at rest at a known position;
//   update     - one sample, real-time safe: no allocation, no lock, no log, no throw; returns a status.
#include <cstdint>
#include <memory>
#include <string>

#include "common/config.hpp"
#include "common/reference.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {

using hddservo::Reference;

struct ControlInput {
  int64_t seq = 0;             // sample index k
  double measured = 0.0;       // y_k with sensor noise [output unit]
  Reference reference;         // r_k (the last one held if reference_missing)
  bool reference_missing = false;
  // r_{k+1} .. r_{k+ahead_count}: the references already streamed for the next samples (caller-owned;
  // ahead_count may be 0), for a law's control-ahead prediction.
  const Reference* ahead = nullptr;
  int ahead_count = 0;
};

inline constexpr int kMaxSubsteps = 4;
inline constexpr int kMaxAhead = 8;  // control-ahead horizon [samples] (control_t.u_ahead)

enum class LawMode : int8_t { follow = 0, seek = 1, settle = 2 };

struct ControlOutput {
  int n_u = 1;                 // sub-samples in u (the plant's control_substeps)
  double u[kMaxSubsteps] = {}; // [A or V], before the amplifier's saturation
  LawMode mode = LawMode::follow;
  bool saturated = false;
  // Control-ahead (optional): the law's predictions of its next outputs u_{k+1} .. u_{k+n_ahead}, made
  // from y_k alone. When controls miss their deadlines the plant applies them in order, instead of holding
  // u_k: a held seek current at a profile's switch would throw the head off the profile. n_ahead = 0: the
  // plant holds u_k.
  int n_ahead = 0;
  double u_ahead[kMaxAhead][kMaxSubsteps] = {};
};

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

// Everything a law may use to design itself at configure time.
struct LawContext {
  const plant::PlantInfo& plant;
  const plant::PlantModel& model;  // for designs that need the plant's linear model
};

// Builds the law a controller YAML describes ("law: pd_lead | ptos | cnf | smc | fssmc | ieej_baseline | two_dof").
std::unique_ptr<ControlLaw> make_law(const Config& law_config, const LawContext& context);

}  // namespace hddservo::controller
