#pragma once
// The CNF paper's VCM actuator (Venkataramanan, Peng, Chen & Lee, IEEE TCST 2003), a Seagate
// ST31276A identified by frequency response, its eq. (4):
//
//   G_v(s) = a wn^2 / (s^2 (s^2 + 2 zeta wn s + wn^2)),   a = 6.4013e7 um/(s^2 V),
//            wn^2 = 2.467e8 rad^2/s^2 (wn = 1.5707e4 rad/s, 2.50 kHz),  2 zeta wn = 2.513e3 rad/s
//            (zeta = 0.080),
//
// input: amplifier voltage u [V], |u| <= 3 V; output: head position y [um]; sampled at T = 1e-4 s
// (10 kHz). Realised as the rigid body driven through the resonance, state x = [y, v, w, w'] with
//   y' = v,  v' = a w,  w'' = -2 zeta wn w' - wn^2 w + wn^2 u
// (w is the "effective" input in volts after the resonance; it equals u at DC, so the static
// acceleration per volt is a, as in eq. (1)). With `rigid_body_only: true` the resonance is
// dropped, giving eqs. (1)-(2), the design model whose ZOH discretization is the paper's eq. (40).
// The coil current is not part of the paper's model (a voltage-driven plant): current() reports 0.
#include <memory>

#include "plant/model.hpp"

namespace hddservo::plant {

// Reads: model (cnf_st31276a), name, sample_time_s, control_substeps, input_limit, last_track,
// acceleration_constant [um/(s^2 V)], resonance { wn_squared_rad2_s2, two_zeta_wn_rad_s },
// rigid_body_only, input_delay_s, source.
std::unique_ptr<PlantModel> make_cnf_st31276a(const Config& c);

}  // namespace hddservo::plant
