# PTOS (Workman 1987, as the CNF paper states it, eqs. (45)-(47)) designed for vcm_emf (track, V, 26.4 kHz),
# for the across-papers table of `servo reproduce shim` (issue 6 item 7).
law: ptos
acceleration_constant: 5.761356753482738e8   # a = (Kt Ra / J) ky / (Rc + Rs) = 951.2 x 3.937e6 / 6.5 [track/(s^2 V)]
u_max: 12.0                                  # [V] the amplifier's supply
design: { bandwidth_hz: 500.0, discount_factor: 0.8 }
estimator: { pole: 0.0, input_lag_s: 9.23076923076923e-05 }
source: "Venkataramanan et al., IEEE TCST 2003, eqs. (45)-(47); design: scan_ptos (scenario/shim_experiment.hpp)"
