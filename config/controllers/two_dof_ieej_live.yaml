# two_dof_ieej.yaml for a live loop that loses samples: the same LQR and notches, the estimator's process
# noise 1e-5 A^2 instead of 1e-4, for `servo demo --real-rate` (config/scenarios/demo_seek_ieej.yaml).
# Why: at 26.4 kHz on a 2-core VM the plant's clock skips samples (1,074 to 9,470 runs in the three recorded
# 2 s seek demos, all but 5 to 8 of them 8 samples or shorter), and through such a gap the plant runs the
# law's last plan open loop. The head then coasts
# on whatever velocity it had, and at 1e-4 A^2 the loop's noise-driven velocity is 177 track/s (1-sigma, true
# head, `servo sim` of demo_seek_ieej while following): 8 samples of it are 0.054 track, and the tail leaves
# the 0.1-track settle band. At 1e-5 A^2 it is 100 track/s. Measured offline (2026-12-16) on the demo's own
# recorded gap patterns (six live runs, 1 to 3 with the 1e-4 law, 4 to 6 with this one) and 180 seeded
# shuffles of them: the recordings pass 6 of 6 at 1e-5
# and 3 of 6 at 1e-4 (runs 1 and 3 fail as they did live, seek settling 12.6 and 10.5 ms against 7; run 4
# fails too), the shuffles 140 of 180 against 101. Of the failures, 27 of 40 at 1e-5 (44 of 82 at 1e-4) have
# a gap longer than the law's 8-sample plan inside the failing seek, which no law rides out (docs/demo.md,
# "The seek law and gaps in the loop").
# Without gaps the price is small but real (`servo sim`): demo_seek_ieej's PES 3-sigma 0.0541 against 0.0545
# track, every seek settling as fast or faster but the first 1-track one (0.38 against 0.27 ms); on
# shim_seek_ieej the 1-track seek overshoots by 0.105 track, past the 0.1 band that two_dof_ieej.yaml was
# tuned to keep, so the paper's scenario keeps that file.
law: two_dof
source: "Shim & Morris Fig. 10 structure; rigid-body LQR + Kalman and notches designed here"
design_model: rigid_body
lqr:
  q_position: 1.0        # [1/track^2]
  q_velocity: 1.0e-8     # [1/(track/s)^2]
  q_current: 0.0         # [1/A^2] (the delayed-input state)
  r_input: 3.0e4         # [1/A^2]
observer:
  process_noise: 1.0e-5  # [A^2]: input-referred model error (two_dof_ieej.yaml: 1.0e-4; the header says why)
  measurement_noise: 2.25e-4  # [track^2] = 0.015^2, the benchmark's sensor noise
notches:                 # the same four as config/controllers/ieej_baseline_tustin.yaml
  - {frequency_hz: 4100,  depth_db: 18, width_hz: 6000}
  - {frequency_hz: 5000,  depth_db: 6,  width_hz: 1500}
  - {frequency_hz: 8200,  depth_db: 12, width_hz: 4000}
  - {frequency_hz: 12300, depth_db: 6,  width_hz: 2500}
