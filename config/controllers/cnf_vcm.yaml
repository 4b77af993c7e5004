# CNF (Venkataramanan et al. 2003), the Sec. IV design procedure, for vcm_emf (track, V, 26.4 kHz), for the
# across-papers table of `servo reproduce shim`. Gains scheduled at the scenario's five seeks.
#
# Why not the ad-hoc design (600 Hz cap, damping 0.3, pole-0.6 estimator): it is designed on the rigid body
# (40) y'' = a u, while on vcm_emf the current lags the voltage by L / (Rc + Rs) = 92.3 us (2.4 samples). With
# that lag the fast loops the 600 Hz cap allows overshoot (15 tracks at 100 tracks) and the lightly damped
# linear part (0.3) rings: it did not settle on the 1000-track seek. Lemma 1 (the linear part must not saturate
# at the seek start) caps wn at about sqrt(input_fraction u_max a / r), 130 Hz at 10000 tracks, so CNF is slow
# on long seeks whatever the cap.
#
# How this design was chosen (scan_cnf in experiments/across_papers.cpp, printed by `servo reproduce shim`,
# about 1 s): the scenario's five seeks (shim_seek.yaml, seed 1, sensor noise 0.015 track) over input_fraction
# {0.97, 1} x max_natural_freq_hz {150 .. 800} x damping {0.3 .. 0.95} x slow_pole_ratio {0.5 .. 1.25} x
# estimator pole {0, 0.3, 0.6} x input_lag_s {0, L/R}, 1440 designs. The rule is PTOS's (ptos_vcm.yaml):
# every seek settles, overshoot <= the 0.1-track band, least worst settling time, ties to the least mean.
# 157 designs are admissible. The pick, measured:
#   settle 1.33 / 2.73 / 3.60 / 4.77 / 7.46 ms, overshoot 0.026 / 0.024 / 0.032 / 0.038 / 0.039 track;
#   worst 7.46 ms, mean 3.98 ms. Every slow_pole_ratio of the grid gives the same seeks at damping 0.9, so the
#   first grid value is kept (the scan keeps the first of equals). The lag-modelled estimator does not help CNF here: its best is
#   19.0 ms worst (8 admissible designs). Our reading, not checked: without the lag model the estimate leads
#   the true velocity by about tau (it credits u at once), a phase lead for CNF's linear loop.
# tests/scenario/shim_experiment_test.cpp checks that this file is the scan's pick.
law: cnf
acceleration_constant: 5.761356753482738e8   # a = (Kt Ra / J) ky / (Rc + Rs) = 951.2 x 3.937e6 / 6.5 [track/(s^2 V)]
u_max: 12.0                                  # [V] the amplifier's supply
design:
  damping: 0.9
  input_fraction: 1.0
  max_natural_freq_hz: 200.0
  slow_pole_ratio: 0.5
  seek_lengths: [1, 10, 100, 1000, 10000]   # the scenario's seeks [track]
estimator: { pole: 0.3, input_lag_s: 0.0 }
source: "Venkataramanan et al., IEEE TCST 2003, Sec. IV design procedure; design: scan_cnf (scenario/shim_experiment.hpp)"
