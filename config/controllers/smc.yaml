# Discrete sliding mode control for track following (Zheng, Chen & Tomizuka, eqs. (2), (8)-(9), Q_f = 1):
#   s = e_1 + h2 e_2,  u = (HB)^{-1} [(1 - qT) s - H A e - (eps T + beta) sat(s/phi)],  beta = HB D + V_a.
# Error dynamics (2) with T = the plant's sample time (ieej_v1: 3.7879e-5 s), kv, ky as in the paper.
# q = 0.1/T and epsilon = 1e-4 as in the paper (Sec. 5). h2, phi, D, V_a are ours (the paper does not give
# them): h2 = 2e-4 s puts the sliding pole near 800 Hz and the loop crossover near 1 kHz like the benchmark's
# example controller; phi = 0.5 track keeps the nominal PES inside the boundary layer (reaching pole
# 1 - qT - (eps T + beta)/phi ~ 0.79); D = 1e-4 A (the benchmark's force-noise sigma), V_a = 0.05 track.
# Notches: the same four as config/controllers/ieej_baseline_tustin.yaml (shared with the Tustin baseline).
law: smc
source: "Zheng, Chen & Tomizuka, FSSMC paper eqs. (2), (8)-(9); h2, phi, D, Va and the estimator are ours"
kv: 951.2            # [m/(s^2 A)], paper Sec. 5
ky: 3.937e6          # [track/m], paper Sec. 5
qT: 0.1              # q = 0.1 / T, paper Sec. 5
epsilon: 1.0e-4      # paper Sec. 5
h2: 2.0e-4           # [s]
phi: 0.5             # [track]
D: 1.0e-4            # [A]
Va: 0.05             # [track]
observer_pole: 0.3   # double pole of the e_2 estimator (z plane)
notches:
  - {frequency_hz: 4100,  depth_db: 18, width_hz: 6000}
  - {frequency_hz: 5000,  depth_db: 6,  width_hz: 1500}
  - {frequency_hz: 8200,  depth_db: 12, width_hz: 4000}
  - {frequency_hz: 12300, depth_db: 6,  width_hz: 2500}
