# PTOS (Workman 1987) with the CNF paper's parameters, eqs. (45)-(46), for cnf_st31276a (volts, um, 10 kHz).
# Source: Venkataramanan et al., IEEE TCST 2003, Sec. IV after eq. (46); estimator eq. (47).
law: ptos
acceleration_constant: 6.4013e7   # a [um/(s^2 V)]
u_max: 3.0                        # [V]
gains:
  k1: 0.0178                      # [V/um]
  k2: 2.997e-5                    # [V s/um]
  alpha: 0.62                     # discount factor
  linear_region: 168.32           # y_l [um]
estimator: { pole: 0.6, position_gain: 4000, input_gain: 5121 }   # eq. (47) as printed
source: "Venkataramanan et al., IEEE TCST 2003, eqs. (45)-(47)"
