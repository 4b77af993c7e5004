#pragma once
// Seek planning: from a start and a target position to a sampled reference trajectory.
//
// Planning runs on the reference generator's non-real-time side when a seek command arrives (it may
// solve small least-squares problems and fill a vector); the real-time side only streams the
// samples.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/plant_design.hpp"

namespace hddservo::refgen {

struct ReferenceSample {
  double position = 0.0;     // r [output unit]
  double velocity = 0.0;     // [output unit / s]
  double current = 0.0;      // [A]; 0 where the profile has no current model
  double feedforward = 0.0;  // u_ff [A or V]
};

class SeekPlanner {
 public:
  virtual ~SeekPlanner() = default;
  virtual std::string name() const = 0;
  // Fills `profile` with the samples from the seek's first sample to the one where the profile
  // reaches `to` at rest (the streamer holds `to` after the last one). `profile` is cleared first;
  // its capacity is reused. Throws std::invalid_argument with a reason when the seek cannot be
  // planned.
  virtual void plan(double from, double to, std::vector<ReferenceSample>& profile) const = 0;
};

// Builds the planner a refgen YAML section describes ("profile: step | min_jerk | shim").
// `plant` is the configuration-time design model (common/plant_design.hpp).
// A refgen YAML's `profile:`, named once.
enum class Profile { step, min_jerk, shim };
const EnumNames<Profile>& profile_names();

std::unique_ptr<SeekPlanner> make_planner(const Config& refgen_config,
                                          const PlantDesignModel& plant);

}  // namespace hddservo::refgen
