# Track following under audio vibration: FSSMC (one phase-rotated peak at 1200 Hz, the main
# peak of audio-vibration set 1) on the IEEJ benchmark plant at 26.4 kHz, control at T/2 through the notches.
# Offline, 2 s: total PES 3-sigma 0.176 track for FSSMC against 0.575 for SMC with the same parameters
# (`servo reproduce fssmc`, peak at 1198.8 Hz). To compare, point `controller:` at ../controllers/smc.yaml.
name: fssmc_follow
plant: ../plants/ieej_v1.yaml
plant_overrides: { variation_case: 0 }
controller: ../controllers/fssmc.yaml
refgen: { profile: step }
disturbances:
  sensor_noise_sigma: 0.015      # [track] (IEEJ benchmark)
  force_noise_sigma: 1.0e-4      # [A] (IEEJ benchmark)
  audio_vibration: { preset: 1 }
seed: 1
initial_position: 0.0
duration_s: 2.0
seeks: []
settle_band: 0.2
criteria: { settle_time_max_s: 0.006, pes_3sigma_max: 0.3 }   # SMC (0.575) fails it
realtime:
  # The IEEJ benchmark's placement and wake-up at 26.4 kHz (the file says why); a key written here overrides it.
  include: ../realtime/ieej_26k4.yaml
