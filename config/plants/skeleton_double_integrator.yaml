# A current-driven double integrator at a rate this VM's timers can hold in real time.
# Same physics as double_integrator.yaml (FSSMC paper eqs. (1)-(2), kv = 951.2 m/(s^2 A) and
# ky = 3.937e6 track/m from the IEEJ benchmark), sampled at 5 kHz instead of 26.4 kHz.
model: double_integrator
name: skeleton_double_integrator
sample_time_s: 2.0e-4     # 5 kHz
kv: 951.2                 # acceleration constant Kf/m [m/(s^2 A)]
ky: 3.937e6               # position gain 1/Tp [track/m]
input_limit: 0.5          # amplifier current limit [A]
last_track: 100000        # stroke [track]
