# Track following on the IEEJ benchmark plant Ver.2 (config/plants/ieej_v2.yaml) with the benchmark's
# disturbances (hdd_distparam_v2.m equals Ver.1's, so the same presets), 1000 revolutions, with the
# example controller of Ver.1 (followdemo.m; the benchmark gives no Ver.2 example). `servo reproduce ieej`
# scores it over the 54 cases.
name: ieej_v2_follow
plant: ../plants/ieej_v2.yaml
controller: ../controllers/ieej_baseline.yaml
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
