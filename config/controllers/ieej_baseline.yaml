# The IEEJ NSS benchmark's example track-following controller:
#   C(z) = (72 z^2 - 141.95 z + 70) / ((z^2 - z) * 1665)  at Ts = 3.7879e-5 s, on e = r - y [track] -> [A],
# followed by four second-order notches at Tu = Ts / 2 (controller/notch.hpp:
#   N(s) = (s^2 + 2 zeta_z w s + w^2) / (s^2 + 2 zeta_p w s + w^2), zeta_p = width / (2 f),
#   zeta_z = zeta_p 10^(-depth/20), Tustin prewarped at f).
# The compensator coefficients are the benchmark's; the notch depths and widths are ours (the benchmark
# leaves them to the designer): chosen by a coordinate search on depth and width (frequencies fixed near
# the modes) that maximises the loop-gain factor keeping all 30 variation cases stable, then rounded.
# Measured (tests/controller/ieej_baseline_test.cpp, multirate closed-loop eigenvalues): all 30 cases stable,
# each stays stable up to x1.91 loop gain (worst case 8; nominal x2.62). Without notches the nominal loop
# is unstable (max |eig| 1.040). An ad-hoc open-loop sweep (not in the tree) put the nominal crossover near
# 0.95 kHz with about 54 deg phase margin.
law: ieej_baseline
source: "IEEJ NSS benchmark example controller; notch depth/width: our design"
numerator: [72.0, -141.95, 70.0]
denominator: [1665.0, -1665.0, 0.0]
notches:
  # 4.1 kHz mode (k = -1, the largest) moves by +-15 % over the cases: a wide, moderately deep notch.
  - {frequency_hz: 4100,  depth_db: 18, width_hz: 6000}
  # 5.0 kHz weak, lightly damped mode (k = 0.03, zeta = 0.001), +-5 %.
  - {frequency_hz: 5000,  depth_db: 6,  width_hz: 1500}
  # 8.2 kHz mode (k = +1), +-15 %.
  - {frequency_hz: 8200,  depth_db: 12, width_hz: 4000}
  # 12.3 kHz mode (k = -1), +-10 %; just below the PES Nyquist frequency (13.2 kHz).
  - {frequency_hz: 12300, depth_db: 6,  width_hz: 2500}
use_feedforward: true
