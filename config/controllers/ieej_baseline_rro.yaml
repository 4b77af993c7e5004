# The IEEJ NSS HDD benchmark's example track-following controller (the law of ieej_baseline.yaml, to the
# digit: PID-like C(z) and the four notches of example1/followdemo.m) with run-out compensation
# (controller/runout_compensator.hpp, docs/runout_compensation.md): a feedforward current per servo sector,
# over the plant's 220 sectors, learned online from the PES by repetitive control and added to the law's
# output current.
law: ieej_baseline
source: "IEEJ NSS HDD benchmark Ver.3.1, example1/followdemo.m (compensator and notch matrices as given) + project run-out compensation"
numerator: [72.0, -141.95, 70.0]
denominator: [1665.0, -1665.0, 0.0]
notches:
  - name: NF_5000
    sample_time_s: 1.893939393939394e-05   # Tc = Ts / 2 [s]
    a: [[1.533, -0.8506], [1, 0]]
    b: [0.9308, 0]
    c: [-0.1097, 0.1333]
    d: 0.9308
  - name: NF_12300
    sample_time_s: 1.893939393939394e-05
    a: [[0.2247, -0.4117], [1, 0]]
    b: [0.6945, 0]
    c: [0.01887, 0.5033]
    d: 0.6945
  - name: NF_8200
    sample_time_s: 1.893939393939394e-05
    a: [[0.8627, -0.4936], [1, 0]]
    b: [0.7434, 0]
    c: [-0.2204, 0.4382]
    d: 0.7434
  - name: NF_4100
    sample_time_s: 1.893939393939394e-05
    a: [[1.606, -0.8177], [1, 0]]
    b: [0.935, 0]
    c: [-0.1059, 0.1206]
    d: 0.935
use_feedforward: true
# Learning with the inverse of the nominal loop's process sensitivity (this law on ieej_v1's design model) at
# the revolution's harmonics in the bands where it holds for all 30 variation cases (their PS within 45 deg
# of the nominal one: up to 2.8 kHz and 4.9 .. 6.9 kHz), gain 0.02 (the error at a learned harmonic shrinks
# by 0.98 per revolution on the nominal loop; the worst case's rate 0.9954, RunoutCompensatorIeej tests),
# no low-pass (Q = 1). Checked at configure time: rho_n < 1 at every learned harmonic.
runout_compensation:
  sectors: 220
  learning: inverse
  bands_hz: [[0, 2800], [4900, 6900]]
  gain: 0.02
  filter_half_width: 0
