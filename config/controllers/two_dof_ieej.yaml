# 2-DOF tracking on the IEEJ benchmark plant in seek mode (ieej_v1, seek_mode: true): the shim profile's
# held current as feed-forward, LQR state feedback on the error to the profile's (position, velocity),
# designed on the rigid body y'' = a i with the benchmark's 10 us input delay folded in (a measured from the
# plant: Kp = 951.2 m/(s^2 A) x 3.937e6 track/m = 3.745e9 track/(s^2 A)); the resonances are left to the
# benchmark baseline's four notches, on the whole input and on the references (controller/two_dof.hpp).
# Tuned on config/scenarios/shim_seek_ieej.yaml (1, 10, 100, 1000, 10000 tracks; `servo sim`): r_input
# 3e3 / 1e4 / 3e4 / 1e5 / 3e5 and process noise 1e-5 / 1e-4 / 1e-3 A^2; kept: the largest feedback gain
# whose overshoot stays inside the 0.1-track settle band on every seek (3e3 and 1e4 ring the arm mode
# through the notched loop: 1.8 and 0.17 tracks on 100 tracks).
law: two_dof
source: "Shim & Morris Fig. 10 structure; rigid-body LQR + Kalman and notches designed here"
design_model: rigid_body
lqr:
  q_position: 1.0        # [1/track^2]
  q_velocity: 1.0e-8     # [1/(track/s)^2]
  q_current: 0.0         # [1/A^2] (the delayed-input state)
  r_input: 3.0e4         # [1/A^2]
observer:
  process_noise: 1.0e-4  # [A^2]: input-referred model error
  measurement_noise: 2.25e-4  # [track^2] = 0.015^2, the benchmark's sensor noise
notches:                 # the same four as config/controllers/ieej_baseline_tustin.yaml
  - {frequency_hz: 4100,  depth_db: 18, width_hz: 6000}
  - {frequency_hz: 5000,  depth_db: 6,  width_hz: 1500}
  - {frequency_hz: 8200,  depth_db: 12, width_hz: 4000}
  - {frequency_hz: 12300, depth_db: 6,  width_hz: 2500}
