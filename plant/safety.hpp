#pragma once
// Drive safety in the plant: the control watchdog's timeout, the crash stops that bound the stroke
// and the emergency retract to the parking ramp (README, "Drive safety"). All keys live in the
// plant YAML.
//
// Geometry [output unit], data band [0, last_track]:
//   inner_crash_stop < 0 <= last_track < park_position <= outer_crash_stop
// (the ramp sits past the data band at the outer diameter, as on a load/unload drive). A head that
// reaches a crash stop at velocity v leaves it at -e v (e: crash_stop_restitution, the coefficient
// of restitution of the stop's elastomer); its position never leaves [inner, outer]. A rebound
// slower than what one period's push adds comes to rest on the stop (restitution 0): one contact,
// one hit.
//
// Retract (modelled on back-EMF retract: with the servo not trusted, the drive senses the
// actuator's velocity from the coil's back-EMF, v_emf = Ke omega, and closes a velocity loop on it
// towards the ramp): per period
//   u = clamp(K_r (s v_r - v_emf), -u_r, u_r),  s = sign(park_position - position),
// with v_r = retract_velocity [output unit / s], u_r = retract_input_limit [input unit: the retract
// current limit for current-driven plants, the retract voltage for voltage-driven ones] and K_r the
// loop gain measured on the model at configure time (PlantEmulator: K_r = 2 / v(4 T), v(4 T) the
// velocity after four periods of unit input from rest, which for a double integrator y'' = a u is
// 4 a T, so the velocity error halves every period). The head is parked when it reaches
// park_position; the ramp's latch then holds it there at rest.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/plant_design.hpp"

namespace hddservo::plant {

struct SafetyConfig {
  // The watchdog: consecutive periods in which no valid control covered the period (neither the
  // answer to the previous sample nor a control-ahead prediction: the input was held), after which
  // the plant latches RETRACT. 0 disables it (lockstep, where controls always arrive, and unit
  // tests).
  int64_t watchdog_samples = 0;
  double watchdog_timeout_s = 0.0;  // the key it was derived from [s]
  double inner_crash_stop = -std::numeric_limits<double>::infinity();
  double outer_crash_stop = std::numeric_limits<double>::infinity();
  double crash_stop_restitution = 0.3;
  double park_position =
      std::numeric_limits<double>::quiet_NaN();  // NaN: no ramp (retract holds 0 input)
  double retract_velocity = 0.0;                 // v_r [output unit / s]
  double retract_input_limit = 0.0;              // u_r [input unit]
};

// The plant YAML keys of drive safety (each model builder accepts them): those read_safety_config
// reads, plus the write gate's write_fault_threshold [output unit; default 0.15 track pitch] and
// write_reenable_samples [default 5], which the monitor's RunInfo reads (scenario::run_info; the
// gate itself is common/write_gate.hpp).
const std::vector<std::string>& safety_keys();
// A model builder's own keys plus the safety keys, for Config::expect_only.
std::vector<std::string> with_safety_keys(std::vector<std::string> model_keys);

// Reads the keys (defaults in the README's "Drive safety" table); throws ConfigError naming the
// file, the key and what was expected.
//   watchdog_timeout_s      0.5e-3 s      (0: off)
//   inner_crash_stop        -0.01 last_track
//   outer_crash_stop        1.01 last_track
//   crash_stop_restitution  0.3            in [0, 1]
//   park_position           (last_track + outer_crash_stop) / 2
//   retract_velocity        5 last_track per second (1e5-track stroke: 5e5 track/s = 5 in/s at 1e5
//   TPI) retract_input_limit     input_limit / 4; a plant without an input_limit: the input that
//   would reach
//                           v_r in 1 ms on the measured loop (PlantEmulator; NaN here until then)
SafetyConfig read_safety_config(const Config& plant_config, const PlantInfo& info);

}  // namespace hddservo::plant
