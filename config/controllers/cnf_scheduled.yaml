# CNF with gains scheduled over seek length (beyond the paper, which notes F and H "should be functions of r"):
# the Sec. IV design procedure (controller/cnf.hpp, design_cnf) at 31 log-spaced lengths from 1 to 1000 um.
# The defaults reproduce the paper's two printed designs: damping 0.3, wn capped at 150 Hz (the 100 um design),
# |F x~(0)| <= 0.97 u_max (gives the 300 um design's 127 Hz), W = diag(1, q / wn^2) with q = 2e-5, and beta
# where the root locus's slower real pole reaches 1.25 wn.
law: cnf
u_max: 3.0                        # [V]; the acceleration constant is measured on the plant's linear model
design:
  damping: 0.3
  max_natural_freq_hz: 150
  input_fraction: 0.97
  velocity_weight: 2.0e-5
  slow_pole_ratio: 1.25
  seek_lengths: { from: 1, to: 1000, count: 31 }   # [output unit]
estimator: { pole: 0.6 }          # eq. (47)'s pole; gains derived from the plant: L = (1 - p)/T, b_u = a T (1 + p)/2
source: "Venkataramanan et al., IEEE TCST 2003, Sec. III-IV design procedure"
