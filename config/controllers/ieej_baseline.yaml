# The IEEJ NSS HDD benchmark's example track-following controller, exactly as example1/followdemo.m
# (Ver.3.1, "PID + Notch Filter", H. Uchida) gives it:
#   C(z) = (2 (z^2 - z) + 0.05 z + 70 (z - 1)^2) / ((z^2 - z) 1665)
#        = (72 z^2 - 141.95 z + 70) / ((z^2 - z) 1665)       at Ts = 3.7879e-5 s, e = r - y [track] -> [A]
# followed by its four notch filters, given as discrete state-space matrices at Tc = Ts / 2 (the
# benchmark's multirate notch; the plant input is held for Tu = Tc). followdemo.m connects them as
#   sys_NF = sys_NF_4100 * sys_NF_8200 * sys_NF_12300 * sys_NF_5000,
# so the signal passes NF_5000 first, then NF_12300, NF_8200 and NF_4100: listed here in that order.
# The matrices are followdemo.m's to the digit. (ieej_baseline_tustin.yaml is the project's earlier
# design with Tustin notches of its own.)
law: ieej_baseline
source: "IEEJ NSS HDD benchmark Ver.3.1, example1/followdemo.m (compensator and notch matrices as given)"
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
