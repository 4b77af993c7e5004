# 2-DOF tracking on vcm_emf (Shim & Morris's plant): the shim profile's voltage as feed-forward, LQR state
# feedback on the error to the profile's (position, velocity, current), current estimator on the position.
# Tuned on config/scenarios/shim_seek.yaml (`servo sim`): r_input 1e-2 / 1e-1 / 1 / 10 x process noise 1e-2 /
# 1e-3. r = 1 with 1e-3 settles as fast as r = 1e-2 (0.15 / 0.38 / 0.68 / 1.29 / 3.11 ms) with overshoot
# 0.054 track at most instead of 0.095, a lower PES (3-sigma 0.074 against 0.091 track), and input noise in
# track following of 0.055 V rms. That last figure matters in real time: a missed deadline applies a
# stale or predicted input, and the error it makes scales with it.
law: two_dof
source: "Shim & Morris Fig. 10 structure; feedback and estimator designed here (the paper leaves them open)"
lqr:
  q_position: 1.0        # [1/track^2]
  q_velocity: 1.0e-8     # [1/(track/s)^2]: damps the error dynamics
  q_current: 0.0         # [1/A^2]
  r_input: 1.0           # [1/V^2]
observer:
  process_noise: 1.0e-3  # [V^2]: input-referred model error
  measurement_noise: 2.25e-4  # [track^2] = 0.015^2, the benchmark's sensor noise
