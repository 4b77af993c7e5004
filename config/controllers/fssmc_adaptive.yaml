# FSSMC with peaks identified online (beyond the paper; its Sec. 4.2 / conclusion name adaptive notch
# filters as the way to find the peaks in real time). Starts as plain SMC (no peaks), identifies the main
# peak in the PES with a cascade of adaptive notch filters (controller/peak_identifier.hpp), and retunes
# the peak filter (same a, b, phase_deg as config/controllers/fssmc.yaml) every 20 ms when an estimate moved by more
# than 5 Hz, after re-running the sliding-surface check (32) and the boundary-layer check on the candidate.
# Every other parameter equals config/controllers/smc.yaml.
law: fssmc
source: "FSSMC (Zheng, Chen & Tomizuka) with online peak identification (ours)"
kv: 951.2
ky: 3.937e6
qT: 0.1
epsilon: 1.0e-4
h2: 2.0e-4
phi: 0.5
D: 1.0e-4
Va: 0.05
observer_pole: 0.3
notches:
  - {frequency_hz: 4100,  depth_db: 18, width_hz: 6000}
  - {frequency_hz: 5000,  depth_db: 6,  width_hz: 1500}
  - {frequency_hz: 8200,  depth_db: 12, width_hz: 4000}
  - {frequency_hz: 12300, depth_db: 6,  width_hz: 2500}
peak_filter:
  a: 0.1
  b: 0.6
  phase_deg: 120
  prewarp: false
  peaks_hz: []
adaptive:
  peaks: 1
  min_hz: 300
  max_hz: 4000
  rho_start: 0.95
  rho_final: 0.995
  rho_time_s: 0.02
  step: 2.0e-3
  power_time_s: 0.005
  settle_hz_per_s: 200
  retune_interval_s: 0.02
  retune_threshold_hz: 5
