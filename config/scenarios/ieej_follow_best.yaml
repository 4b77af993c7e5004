# Track following on the IEEJ benchmark plant (Ver.1) with every benchmark disturbance, as
# ieej_follow.yaml, with the follower designed for the benchmark's non-repeatable disturbances
# (config/controllers/ieej_follower.yaml, written by `servo design-follower`, docs/follower_design.md) and
# run-out compensation learned online (config/controllers/ieej_follower_rro.yaml, docs/runout_compensation.md).
# `servo sim config/scenarios/ieej_follow_best.yaml --cases all` runs the 30 plant variations.
name: ieej_follow_best
plant: ../plants/ieej_v1.yaml
controller: ../controllers/ieej_follower_rro.yaml
refgen: { profile: step }
disturbances:
  sensor_noise_sigma: 0.015       # [track]
  force_noise_sigma: 1.0e-4       # [A], 1 sigma at Ts as the benchmark defines it
  force_noise_sigma_at: sample
  flutter: { preset: ieej_v1 }    # nine resonant NRRO modes, 750 .. 5000 Hz
  rro: { preset: ieej_v1 }        # SetRRO.m: 120 / 240 / 360 Hz at fixed phases + the written-in sequence
seed: 1
initial_position: 0.0
duration_s: 8.3433333             # 1001 revolutions: the first 10 ms are dropped
settle_band: 0.1
criteria:
  pes_3sigma_max: 0.2             # [track]
realtime:
  # The IEEJ benchmark's placement and wake-up at 26.4 kHz (the file says why); a key written here overrides it.
  include: ../realtime/ieej_26k4.yaml
