# config/scenarios/demo.yaml (the skeleton plant at 5 kHz, a 200-track seek, track following, a seek back)
# with the example plugin in place of pd_lead: `./servo sim examples/pd_lead_plugin/pd_lead_plugin_demo.yaml`.
name: pd_lead_plugin_demo
plant: ../../config/plants/skeleton_double_integrator.yaml
controller: pd_lead_plugin.yaml
refgen:
  profile: min_jerk
  max_acceleration: 5.0e7        # [track/s^2]: a 200-track seek in 4.8 ms (24 samples), 3 % of K * 0.5 A
  acceleration_constant: 3.7449e9
disturbances:
  sensor_noise_sigma: 0.015      # [track] (IEEJ benchmark)
  force_noise_sigma: 1.0e-4      # [A] (IEEJ benchmark)
seed: 7
initial_position: 1000
duration_s: 2.0
seeks:
  - { at_s: 0.5, target: 1200 }
  - { at_s: 1.2, target: 1000 }
settle_band: 0.3                # [track]: about 5 x the true-position sigma under this noise
criteria:
  settle_time_max_s: 0.02
  pes_3sigma_max: 0.25           # [track]: sim gives 0.143, launches 0.146 to 0.158 (README, Timing semantics); this VM's stalls cost misses
realtime:
  time_scale: 1.0
