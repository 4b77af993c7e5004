# `servo demo`, part 1: seeks on the IEEJ benchmark plant at its real rate (26.4 kHz, T = 37.9 us), out
# and back, with the Shim & Morris time-optimal profile (back-EMF and coil inductance, behind a 600 Hz
# current loop) and the 2-DOF law; between seeks the same law follows the track. The plant, law and
# profile are shim_seek_ieej.yaml's; only the seeks and the length differ (2 s, so it can be watched).
name: demo_seek_ieej
plant: ../plants/ieej_v1.yaml
plant_overrides: { seek_mode: true, input_limit: 1.0 }   # VCM current limit [A] (ours: the benchmark states none here)
controller: ../controllers/two_dof_ieej_live.yaml   # two_dof_ieej.yaml with an estimator for a loop that loses samples (its header)
refgen:
  profile: shim
  current_limit_a: 0.9                   # the feed-forward uses 0.9 A of the 1 A: headroom for feedback
  current_loop_hz: 600                   # shim_seek_ieej.yaml says how 600 Hz was chosen
  velocity_limit_track_per_s: 5.9055e6   # velocity safety limit: 1.5 m/s at 3.937e6 track/m
  R_diagonal: [0.25, 0.5, 1.0]           # eq. (6) weights (position, velocity, current)
  final_tolerance: { position_track: 0.05, velocity_track_per_s: 50.0, current_a: 0.01 }
disturbances: { sensor_noise_sigma: 0.015 }
seed: 1
initial_position: 1000.0
duration_s: 2.0
seeks:                                   # 1, 10, 100, 1,000 and 10,000 tracks out, then back
  - { at_s: 0.05, target: 1001.0 }
  - { at_s: 0.15, target: 1011.0 }
  - { at_s: 0.30, target: 1111.0 }
  - { at_s: 0.50, target: 2111.0 }
  - { at_s: 0.75, target: 12111.0 }
  - { at_s: 1.10, target: 2111.0 }
  - { at_s: 1.40, target: 1111.0 }
  - { at_s: 1.60, target: 1011.0 }
  - { at_s: 1.75, target: 1001.0 }
  - { at_s: 1.85, target: 1000.0 }
settle_band: 0.1
# skipped_samples_fraction_max: the live plant skips no sample (an emulator stall dilates time, and a
# controller's miss runs every tick), so a run that skips any is an anomaly the summary names; the bound is
# left at 0.3, above the default 5 %, so that such a run is still judged on its seeks.
criteria: { settle_time_max_s: 0.007, pes_3sigma_max: 0.5, skipped_samples_fraction_max: 0.3 }
realtime:
  # The IEEJ benchmark's placement and wake-up at 26.4 kHz (the file says why); a key written here overrides it.
  include: ../realtime/ieej_26k4.yaml
