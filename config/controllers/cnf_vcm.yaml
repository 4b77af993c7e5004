# CNF (Venkataramanan et al. 2003), the Sec. IV design procedure, for vcm_emf (track, V, 26.4 kHz),
# for the across-papers table of `servo reproduce shim` (issue 6 item 7).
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
