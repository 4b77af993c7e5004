# 2-DOF tracking on vcm_emf (Shim & Morris's plant): the shim profile's voltage as feed-forward, LQR state
# feedback on the error to the profile's (position, velocity, current), current estimator on the position.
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
