#pragma once
// The IEEJ NSS hard-disk-drive benchmark plant (Ver.1), full-order model, as used by the FSSMC
// paper (Zheng, Chen & Tomizuka, Sec. 5, Fig. 1; IEEJ 2007):
//
//   P(s) = Kp * sum_{i=1..7} k_i / (s^2 + 2 zeta_i w_i s + w_i^2) * exp(-s Td)     [track / A]
//   Kp   = (Kf / m) / Tp                                                             [track / (s^2
//   A)]
//
// with Kf = 0.9512 N/A, m = 1e-3 kg, Tp = 2.54e-7 m (so Kf/m = kv = 951.2 m/(s^2 A), 1/Tp = ky =
// 3.937e6 track/m), seven modes (90 Hz 0.5 +1; 4.1 kHz, 8.2, 12.3, 16.4 kHz at zeta 0.02 with
// alternating signs; 3 kHz and 5 kHz weak modes), Td = 10 us, PES at Ts = 60/7200/220 s and the
// control held at Tu = Ts/2. For seeking (`seek_mode: true`) mode 1 becomes the rigid body 1/s^2 (k
// = 1, w = 0).
//
// State (well scaled for the matrix exponential): per flexible mode i, [q_i, q_i' / w_i] in tracks,
// with
//   q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i = Kp k_i u,   position y = sum_i q_i;
// so  d/dt [q, p] = [[0, w], [-w, -2 zeta w]] [q, p] + [0, Kp k / w] u  (p = q'/w).
// The rigid body (seek mode) uses [q, q' Ts]: d/dt [q, r] = [[0, 1/Ts], [0, 0]] [q, r] + [0, Kp Ts]
// u.
//
// "At rest at p" (reset): with mode 1 a 90 Hz spring there is no pure integrator, so a head can
// only rest at p under a constant holding current u0 = p / P(0). The rest state is the equilibrium
// of the modes for that current, q_i = Kp k_i u0 / w_i^2, all velocities zero (rest_direction =
// that state per track). The head stays there only if the controller supplies u0 (the baseline law
// does: it starts its integrator at the plant's holding current); the input-delay register starts
// at zero, i.e. the first Td of the first sub-sample sees no current. In seek mode the rigid body
// rests anywhere with u = 0: rest_direction puts q_1 = p and leaves the flexible modes at zero.
//
// The 30 variation cases (the benchmark's set): case c = 1..30, idx = c - 1,
//   loop gain  l = idx % 3        : Kp x {1.0, 1.1, 0.9}
//   gain set   g = (idx / 3) % 2  : {as listed; modes 6 and 7 with the sign of k flipped}
//   freq. set  f = idx / 6        : modes 2..7 frequencies x (1 + delta/100) with delta =
//       f0 {0,0,0,0,0,0}; f1 {+15,+15,+10,+10,+5,+5}; f2 = -f1; f3 {+15,-15,-10,+10,+5,+5}; f4 =
//       -f3 [%]
// (loop gain runs fastest). Case 0 is the nominal plant (equal to case 1).
// Ver.2 (`model: ieej_v2`, config/plants/ieej_v2.yaml, hdd_plantparam_v2.m): its own 7 modes and Kf
// = 1.0, and 54 cases: model m = 1..18 changes every mode's frequency, damping and gain by the rows
// pert_idx(m) of DeltaFn / DeltaZeta / DeltaGain, inside the same three loop gains (c = 3 (m - 1) +
// g + 1, below).
#include <memory>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "plant/linear_model.hpp"

namespace hddservo::plant {

struct IeejMode {
  double frequency_hz = 0.0;  // natural frequency F_i [Hz]; 0 means a rigid body 1/s^2
  double damping = 0.0;       // zeta_i [-]
  double gain = 0.0;          // residue k_i [-]
};

struct IeejParams {
  std::string name = "ieej_v1";
  double force_constant_n_per_a = 0.9512;        // Kf [N/A]
  double mass_kg = 1e-3;                         // m [kg]
  double track_pitch_m = 2.54e-7;                // Tp [m]
  double loop_gain = 1.0;                        // multiplies Kp (variation cases) [-]
  std::vector<IeejMode> modes;                   // benchmark order: mode 1 first
  double input_delay_s = 1e-5;                   // Td [s]
  double sample_time_s = 60.0 / 7200.0 / 220.0;  // Ts [s]
  int control_substeps = 2;                      // Tu = Ts / control_substeps
  double input_limit = 0.0;                      // [A], 0: none
  double last_track = 1e9;                       // [track]
  bool seek_mode = false;
  int variation_case = 0;
  int benchmark_version = 1;  // 1: Ver.1 (hdd_plantparam_v1.m), 2: Ver.2 (hdd_plantparam_v2.m)

  double acceleration_constant() const {  // Kp [track / (s^2 A)], loop gain included
    return loop_gain * force_constant_n_per_a / mass_kg / track_pitch_m;
  }
};

// The benchmark's variation cases.
int ieej_variation_count(int version = 1);  // Ver.1: 30, Ver.2: 54 (18 models x 3 loop gains)
int ieej_model_count(int version = 1);      // Ver.1: 10, Ver.2: 18
// e.g. "case 7: freq +15/+15/+10/+10/+5/+5 %, k as listed, loop gain 1.0" (Ver.2: "case 7: Model 3,
// loop gain 1")
std::string ieej_variation_label(int c, int version = 1);
// The benchmark's own numbering (hdd_plantparam_v1.m, example1/evperf.m): model m = 1..10 is row m
// of pert_idx (frequency set (m-1)/2, gain set (m-1)%2), run inside loop gain DeltaKp = 0, +10 %,
// -10 % (gain index 0, 1, 2). Our case c = 3 (m - 1) + gain index + 1, so c <-> (m, gain) both
// ways:
struct IeejBenchmarkCase {
  int model = 1;            // m = 1..10
  int loop_gain_index = 0;  // 0: loop gain 1, 1: +10 %, 2: -10 %
};
// Ver.2 (hdd_plantparam_v2.m) numbers the same way with m = 1..18 (pert_idx rows: frequency row
// (m-1)/6, damping row ((m-1)/2) % 3, gain row (m-1) % 2), so c = 1..54.
IeejBenchmarkCase ieej_benchmark_case(int c, int version = 1);  // c = 1..30 (54); throws otherwise
int ieej_case_number(int model, int loop_gain_index,
                     int version = 1);  // inverse; throws on m or index out of range
std::string ieej_benchmark_label(int c, int version = 1);  // e.g. "Model 5, loop gain +10 %"
// Applies case c (0..30) to nominal parameters with the benchmark's 7 modes; case 0 returns them
// unchanged. Throws std::invalid_argument if c is out of range or a case > 0 is asked of a model
// without 7 modes.
IeejParams apply_ieej_variation(const IeejParams& nominal, int c);

// Reads a plant YAML (`model: ieej_v1` or `ieej_v2`); every key is checked, the variation and seek
// mode applied.
IeejParams load_ieej_v1(const Config& c);
// The continuous modal model, rows and rest state described above.
LinearPlantSpec ieej_spec(const IeejParams& p);
// Builder for the factory in plant/models.cpp.
std::unique_ptr<LinearPlantModel> make_ieej_v1(const Config& c);
// The benchmark version of a plant model: 2 for ieej_v2 (54 variation cases), else 1 (30).
inline int ieej_benchmark_version(PlantModelKind model) {
  return model == PlantModelKind::ieej_v2 ? 2 : 1;
}

}  // namespace hddservo::plant
