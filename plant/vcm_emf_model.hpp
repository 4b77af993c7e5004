#pragma once
// Shim & Morris's VCM with back-EMF and coil inductance, driven by a voltage power amplifier
// (the paper's Section II.A, eq. (1)).
//
// States, scaled as in the paper so that the three are of comparable size in a seek:
//   x1 = Ra theta TPI           head position          [track]
//   x2 = Ra theta' TPI Ts       head velocity          [track / sample]
//   x3 = i                      coil current           [A]
// Dynamics (R = Rc + Rs: the current-sense resistor is in series with the coil, so it loads the
// amplifier like coil resistance; eq. (1) writes only Rc, i.e. it lumps the two):
//   x1' = x2 / Ts
//   x2' = (Kt Ra TPI Ts / J) x3
//   x3' = u / L - Ke / (L Ra TPI Ts) x2 - (R / L) x3
// Input u: amplifier output voltage [V], |u| <= input_limit (the supply; the emulator saturates).
// Output: x1 [track]. velocity() reports x2 / Ts [track / s].
// TPI here is tracks per metre (tracks per inch / 0.0254) so that Ra [m] TPI is in track / rad.
#include <memory>

#include "plant/linear_model.hpp"

namespace hddservo::plant {

struct VcmEmfParams {
  double inertia_kg_m2 = 0.0;             // J
  double torque_constant_nm_per_a = 0.0;  // Kt
  double back_emf_v_s_per_rad = 0.0;      // Ke
  double inductance_h = 0.0;              // L
  double coil_resistance_ohm = 0.0;       // Rc
  double sense_resistance_ohm = 0.0;      // Rs
  double arm_length_m = 0.0;              // Ra
  double tracks_per_m = 0.0;              // TPI in track / m
  double sample_time_s = 0.0;             // Ts
};

// The continuous model of eq. (1) in the paper's state scaling (A, B, C = position row).
ContinuousStateSpace vcm_emf_continuous(const VcmEmfParams& p);

// Builder for `model: vcm_emf`. Throws ConfigError naming file, key and expectation.
std::unique_ptr<PlantModel> make_vcm_emf(const Config& c);

}  // namespace hddservo::plant
