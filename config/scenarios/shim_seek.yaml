# Seeks on vcm_emf with the Shim & Morris closed-form time-optimal profile and the 2-DOF law.
name: shim_seek
plant: ../plants/vcm_emf.yaml
controller: ../controllers/two_dof_vcm.yaml
refgen:
  profile: shim
  velocity_limit_track_per_s: 5.9055e6   # velocity safety limit: 1.5 m/s at 3.937e6 track/m
  voltage_limit_v: 11.0                  # the feed-forward uses 11 V of the 12 V supply: 1 V headroom for feedback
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
criteria: { settle_time_max_s: 0.005, pes_3sigma_max: 0.5 }
realtime:
  # The IEEJ benchmark's placement and wake-up at 26.4 kHz (the file says why); a key written here overrides it.
  include: ../realtime/ieej_26k4.yaml
