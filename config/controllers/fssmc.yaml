# Frequency-shaped SMC (Zheng, Chen & Tomizuka, eqs. (3)-(8)) with a peak filter (20)/(26) at the peak
# of the PES spectrum ("the peaks of Q_f are selected at the frequencies where PES is large", Sec. 2.2);
# every other parameter equals config/controllers/smc.yaml ("all the parameters in the controller ... are
# set the same", Sec. 5). This file is tuned for audio-vibration set 1 (main peak 1200 Hz); `servo
# reproduce fssmc` replaces peaks_hz with the peak it picks from each set's SMC PES spectrum.
#
# Deviations from the paper, both measured:
#  - its three-peak example (a = 0.03, b = 3; 900 / 1170 / 2500 Hz) is REFUSED by the sliding-surface check
#    of eq. (32) for h2 between about 1.8e-5 s and 4.4e-2 s, our h2 = 2e-4 s included (the roots of (29)
#    cross into the right half plane: tests/controller/fssmc_test.cpp, PapersThreePeakExampleOverARangeOfH2);
#  - with b = 0.3 its surface passes, but the full loop on ieej_v1 (delay, resonances, notches) diverges:
#    the peaks also multiply the derivative part of eq. (8) near and above crossover. A single, lower
#    (b/a = 2), wider (a = 0.1) peak is what kept the loop stable and lowered the PES (scan in the report).
law: fssmc
source: "Zheng, Chen & Tomizuka, FSSMC paper eqs. (3)-(8), (20), (26); one peak, a = 0.1, b = 0.2 (see above)"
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
  b: 0.2
  prewarp: false        # the paper's plain Tustin (26)
  peaks_hz: [1200]
