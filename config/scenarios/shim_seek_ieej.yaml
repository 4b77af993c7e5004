# Seeks on the IEEJ benchmark plant (seek mode: mode 1 replaced by the rigid body, 26.4 kHz, input
# updated at T/2) with the Shim & Morris profile designed behind a current loop, and the 2-DOF law.
name: shim_seek_ieej
plant: ../plants/ieej_v1.yaml
plant_overrides: { seek_mode: true, input_limit: 1.0 }   # VCM current limit [A] (ours: the benchmark states none here)
controller: ../controllers/two_dof_ieej.yaml
refgen:
  profile: shim
  current_limit_a: 0.9                   # the feed-forward uses 0.9 A of the 1 A: headroom for feedback
  # Design current loop: bounds the current slew (refgen/shim_morris.hpp). Scanned 400..1000 Hz with the
  # 2-DOF law: 600 Hz is the fastest whose overshoot stays inside the settle band on every seek
  # (measured 0.27 / 0.99 / 1.55 / 2.80 / 6.06 ms; 700 Hz: 5.19 ms on 10000 tracks but 0.116 track overshoot).
  current_loop_hz: 600
  velocity_limit_track_per_s: 5.9055e6   # velocity safety limit: 1.5 m/s at 3.937e6 track/m
  R_diagonal: [0.25, 0.5, 1.0]           # eq. (6) weights (position, velocity, current)
  final_tolerance: { position_track: 0.05, velocity_track_per_s: 50.0, current_a: 0.01 }
disturbances: { sensor_noise_sigma: 0.015 }
seed: 1
initial_position: 1000.0
duration_s: 0.06
seeks:
  - { at_s: 0.002, target: 1001.0 }
  - { at_s: 0.008, target: 1011.0 }
  - { at_s: 0.014, target: 1111.0 }
  - { at_s: 0.020, target: 2111.0 }
  - { at_s: 0.030, target: 12111.0 }
settle_band: 0.1
criteria: { settle_time_max_s: 0.007, pes_3sigma_max: 0.5 }
realtime:
  # The IEEJ benchmark's placement and wake-up at 26.4 kHz (the file says why); a key written here overrides it.
  include: ../realtime/ieej_26k4.yaml
