# IEEJ NSS HDD benchmark plant, Ver.2 (hdd_plantparam_v2.m of the benchmark Ver.3.1, public repository
# macs-lab/NSS-HDD-Benchmark): the same form as ieej_v1.yaml,
#   P(s) = Kp * sum_i k_i / (s^2 + 2 zeta_i w_i s + w_i^2) * exp(-s Td),  Kp = (Kf / m) / Tp,
# with its own modes and Kf = 1.0 N/A ("0.9512 -> 1.0 ver.2"). Its 54 variation cases: model m = 1..18
# (pert_idx rows: frequency, damping and gain changes of every mode, plant/ieej_model.hpp) inside loop gain
# 1, +10 %, -10 %; our case c = 3 (m - 1) + g + 1. Its disturbances (hdd_distparam_v2.m) equal Ver.1's.
model: ieej_v2
name: ieej_v2
source: "IEEJ NSS HDD benchmark Ver.3.1, hdd_plantparam_v2.m"
sample_time_s: 3.787878787878788e-05   # Ts = 60 / 7200 / 220 [s]
spindle_rpm: 7200
servo_sectors: 220
control_substeps: 2                    # Tu = Ts / 2
force_constant_n_per_a: 1.0            # Kf [N/A], Ver.2
mass_kg: 1.0e-3                        # m [kg]
track_pitch_m: 2.54e-7                 # Tp [m] (100 ktpi)
loop_gain: 1.0
input_delay_s: 1.0e-5                  # Td [s]
# MechFn0, MechZeta0, MechGain0 of hdd_plantparam_v2.m, in its order.
modes:
  - {frequency_hz: 90,    damping: 0.5,   gain: 1.0}
  - {frequency_hz: 3000,  damping: 0.01,  gain: -0.01}
  - {frequency_hz: 4100,  damping: 0.03,  gain: -1.0}
  - {frequency_hz: 5000,  damping: 0.01,  gain: 0.3}
  - {frequency_hz: 7000,  damping: 0.01,  gain: -1.0}
  - {frequency_hz: 12300, damping: 0.005, gain: 1.0}
  - {frequency_hz: 16400, damping: 0.005, gain: -1.0}
seek_mode: false
variation_case: 0
# Drive safety (README, "Drive safety"; plant/safety.hpp), defaults with last_track 1e9 (no stroke given):
# watchdog_timeout_s 0.5e-3 [s], crash stops at -1e7 and 1.01e9 [track], crash_stop_restitution 0.3,
# park_position 1.005e9 [track], retract_velocity 5e9 [track/s], retract_input_limit: the current that
# reaches it in 1 ms (no input_limit), write_fault_threshold 0.15 [track], write_reenable_samples 5.
