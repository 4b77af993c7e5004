# PD with filtered derivative, designed for a 300 Hz crossover on the skeleton double integrator:
# kp = wc^2 / K, kd = 2 zeta wc / K with K = kv * ky = 3.7449e9 track/(s^2 A).
law: pd_lead
design:
  bandwidth_hz: 300
  damping: 0.8
  acceleration_constant: 3.7449e9
derivative_filter_hz: 1500
