# CNF with the paper's printed gains for cnf_st31276a (volts, um, 10 kHz), eqs. (41)-(44).
# A seek uses the first entry whose seek_length >= |target - start| (the last one beyond 300 um).
# H here is the paper's printed "H" of (41): the nonlinear gain B'P(A + BF) (see controller/cnf.hpp).
law: cnf
acceleration_constant: 6.4013e7   # a [um/(s^2 V)], design model eq. (40)
u_max: 3.0                        # [V]
gains:
  - { seek_length: 100, F: [-0.013481, -9.2629e-6], H: [0.0135, 2.58562e-5], beta: 1.36 }    # eq. (43)
  - { seek_length: 300, F: [-9.7076e-3, -7.7886e-6], H: [9.6646e-3, 2.1593e-5], beta: 1.4 }  # eq. (44)
estimator: { pole: 0.6, position_gain: 4000, input_gain: 5121 }   # eq. (47) as printed
source: "Venkataramanan et al., IEEE TCST 2003, eqs. (39), (41)-(44), (47)"
