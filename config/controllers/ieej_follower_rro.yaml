# config/controllers/ieej_follower.yaml (written by `servo design-follower`, docs/follower_design.md) with run-out
# compensation (docs/runout_compensation.md): the same law, numbers and sections, then the per-sector feedforward.
# The law part is a copy of ieej_follower.yaml: rerun the command, then copy its law part here.
law: ieej_baseline
source: "servo design-follower (docs/follower_design.md)"
numerator: [0.045524200180661285, -0.089379804705498528, 0.043874728075514249]
denominator: [1, -0.79724522389032215, -0.20275477610967785]
notches:
  - name: BQ_7029
    sample_time_s: 1.8939393939393939e-05
    a: [[0, 1], [-0.73169640786040935, 1.1604272761301515]]
    b: [0, 1]
    c: [0.0702722945848967, -0.07646360227607496]
    d: 0.94926361632691136
  - name: BQ_2921
    sample_time_s: 1.8939393939393939e-05
    a: [[0, 1], [-0.73047866164230102, 1.6269752327710407]]
    b: [0, 1]
    c: [-0.050722263314665006, 0.069390507473134244]
    d: 1.0357749576212085
  - name: BQ_907
    sample_time_s: 1.8939393939393939e-05
    a: [[0, 1], [-0.94592865922748581, 1.9346021242171212]]
    b: [0, 1]
    c: [-0.0069663644665114433, 0.0052740147312715369]
    d: 1.0031543053981182
  - name: BQ_4856
    sample_time_s: 1.8939393939393939e-05
    a: [[0, 1], [-0.72015022126116301, 1.4408745019761795]]
    b: [0, 1]
    c: [-0.0041743306758225129, -0.028380420787027516]
    d: 0.9923423281275654
  - name: NF_5000
    sample_time_s: 1.8939393939393939e-05
    a: [[1.5329999999999999, -0.85060000000000002], [1, 0]]
    b: [0.93079999999999996, 0]
    c: [-0.10970000000000001, 0.1333]
    d: 0.93079999999999996
  - name: NF_12300
    sample_time_s: 1.8939393939393939e-05
    a: [[0.22470000000000001, -0.41170000000000001], [1, 0]]
    b: [0.69450000000000001, 0]
    c: [0.018870000000000001, 0.50329999999999997]
    d: 0.69450000000000001
  - name: NF_8200
    sample_time_s: 1.8939393939393939e-05
    a: [[0.86270000000000002, -0.49359999999999998], [1, 0]]
    b: [0.74339999999999995, 0]
    c: [-0.22040000000000001, 0.43819999999999998]
    d: 0.74339999999999995
  - name: NF_4100
    sample_time_s: 1.8939393939393939e-05
    a: [[1.6060000000000001, -0.81769999999999998], [1, 0]]
    b: [0.93500000000000005, 0]
    c: [-0.10589999999999999, 0.1206]
    d: 0.93500000000000005
use_feedforward: true
runout_compensation:
  sectors: 220
  learning: inverse
  bands_hz: [[0, 130]]
  gain: 0.02
  filter_half_width: 0
  # The nominal inverse converges on every case only where every case's PS is within 90 degrees of the
  # nominal: on Ver.1 not above 7 kHz, and on Ver.2 its 0-2.8 kHz band already diverges on 28 of the 54
  # cases. So above the first harmonic each drive identifies its own PS per harmonic and learns with its
  # inverse (controller/harmonic_identification.hpp, docs/runout_compensation.md "Identified harmonics").
  identified_bands_hz: [[200, 13100]]
  identified_gain: 0.03
  identification_prior_pes: 1.0e-4
