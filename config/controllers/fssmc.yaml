# Frequency-shaped SMC (Zheng, Chen & Tomizuka, eqs. (3)-(8)) with a peak filter (20)/(26) at the peak
# of the PES spectrum ("the peaks of Q_f are selected at the frequencies where PES is large", Sec. 2.2);
# every other parameter equals config/controllers/smc.yaml ("all the parameters in the controller ... are
# set the same", Sec. 5). This file is tuned for audio-vibration set 1 (main peak 1200 Hz); `servo
# reproduce fssmc` replaces peaks_hz with the peak it picks from each set's SMC PES spectrum.
#
# Deviations from the paper, all measured by `servo reproduce fssmc` (its design scan):
#  - its three-peak example (a = 0.03, b = 3; 900 / 1170 / 2500 Hz) is REFUSED by the sliding-surface check
#    of eq. (32) for h2 between about 1.8e-5 s and 4.4e-2 s, our h2 = 2e-4 s included (the roots of (29)
#    cross into the right half plane: tests/controller/fssmc_test.cpp, PapersThreePeakExampleOverARangeOfH2);
#  - on ieej_v1 (input delay, resonances, notches, crossover ~1 kHz) the paper's peak (20) has zero phase at
#    the peak and phase lag just above it: near crossover that eats the phase margin (measured peak
#    sensitivity 15 dB with b/a = 2 at 1200 Hz, against 10 dB for SMC) and above crossover (vibration set 3,
#    2500 Hz) it raises the PES (-19 %). The phase-rotated peak of controller/peak_filter.hpp, with the
#    resonant part leading by phase_deg = 120 deg at the peak, adds the loop gain away from the critical point:
#    it lowers the PES on all three sets and the peak sensitivity (about 8 dB) at the same time;
#  - b/a = 6 (a = 0.1, b = 0.6) and 120 deg: the design scan's pick, the largest worst-set PES reduction
#    among designs whose measured peak sensitivity is no higher than SMC's and whose surface roots (32) stay
#    within |z| <= 0.98. The scan runs on seed 7; the reported numbers use seed 1.
law: fssmc
source: "Zheng, Chen & Tomizuka, FSSMC paper eqs. (3)-(8), (20), (26); one phase-rotated peak, a = 0.1, b = 0.6, 120 deg (see above)"
kv: 951.2
ky: 3.937e6
qT: 0.1
epsilon: 1.0e-4
h2: 2.0e-4
phi: 0.5
D: 1.0e-4
Va: 0.05
observer_pole: 0.3
notches:
  - {frequency_hz: 4100,  depth_db: 18, width_hz: 6000}
  - {frequency_hz: 5000,  depth_db: 6,  width_hz: 1500}
  - {frequency_hz: 8200,  depth_db: 12, width_hz: 4000}
  - {frequency_hz: 12300, depth_db: 6,  width_hz: 2500}
peak_filter:
  a: 0.1
  b: 0.6
  phase_deg: 120        # resonant part's phase at the peak (0: the paper's eq. (20))
  prewarp: false        # the paper's plain Tustin (26)
  peaks_hz: [1200]
