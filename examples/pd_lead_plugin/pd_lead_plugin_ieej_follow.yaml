# config/scenarios/ieej_follow_pd_lead.yaml (track following on the IEEJ benchmark plant at 26.4 kHz, every
# benchmark disturbance, 1001 revolutions) with the example plugin in place of pd_lead:
# `./servo sim examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml`, `./servo launch` the same.
name: pd_lead_plugin_ieej_follow
plant: ../../config/plants/ieej_v1.yaml
controller: pd_lead_plugin_ieej.yaml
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
  include: ../../config/realtime/ieej_26k4.yaml
