#pragma once
// Repeatable run-out compensation for any law: a per-sector feedforward current learned online from
// the PES by repetitive control, added to the law's output.
//
// The run-out of a disk repeats every revolution of N servo sectors (one plant sample each: ieej_v1
// 26.4 kHz / 120 Hz = 220), so sample k is sector k mod N (plant/disturbance_sources.hpp: d_k =
// table[k mod N]). The compensator keeps one current u_ff[s] per sector [input unit] and adds it to
// every sub-sample input the law outputs for sample k (out.u[i] += u_ff[k mod N]; the control-ahead
// predictions for k + 1 + h get u_ff[(k + 1 + h) mod N]). It is added to the current, not to the
// reference: PES is y - r, and a reference that moved with the run-out would make the head follow
// it rather than cancel it; at the input the converged table is -d / P at the harmonics, whatever
// the law (header of the law file key below), and the law's own loop is unchanged.
//
// Learning (plug-in repetitive control), with e_k = r_k - y_k [output unit] the PES of sample k:
//   raw[s] = u_ff[s] + gamma sum_i kappa_i e_{s + i},  s = (k - M) mod N (U1) u_ff[(s - h) mod N] =
//   sum_{i=-h..h} q_i raw[(s - h + i) mod N]                              (U2)
// gamma the learning gain, K(z) = sum_i kappa_i z^i the learning filter on the PES, M its newest
// tap (the sector is learned once e of M samples later is in), q the zero-phase triangular
// low-pass. Two learning filters (the law file's `learning`):
//   lead:    K = z^m, a lead of m samples that compensates the phase lag of the loop's process
//            sensitivity PS (u_ff -> y); gamma in [input unit / output unit];
//   inverse: K = W / PS_nom at the harmonics, the inverse of the nominal loop (law and design
//   model) in
//            the learning bands (W_n = 1 for f_n in one of bands_hz, else 0): N taps kappa_i,
//            i = M - N + 1 .. M, kappa_i = (1/N) sum_n W_n / PS_n e^{-j w_n i} (exact at the N
//            harmonics, whatever M), so on the nominal loop rho_n = Q_n |1 - gamma| in the band;
//            gamma dimensionless.
// The general convergence factor is rho_n = Q_n |1 - gamma K(e^{j w_n}) PS(e^{j w_n})| (below with
// z^m). q is
//   q_i = (h + 1 - |i|) / (h + 1)^2,   Q(w) = (sin((h + 1) w / 2) / ((h + 1) sin(w / 2)))^2  in [0,
//   1]
// (h = 0: no filter). Every sector is rewritten once a revolution, after the value written one
// revolution before was applied (the feedforward of sample k is read before (U1)-(U2) run), so in
// revolution terms
//   u_{j+1} = Q(z) (u_j + gamma z^m e_j),   e_j = -(S d + PS u_j)   (r = 0)
//   e_{j+1} - e* = Q (1 - gamma e^{jwm} PS(e^{jw})) (e_j - e*)   at each harmonic w_n = 2 pi n / N.
// The learning converges when rho_n = |Q(w_n)| |1 - gamma e^{j w_n m} PS(e^{j w_n})| < 1 at every
// harmonic n = 1 .. N/2, and the error at harmonic n then shrinks by rho_n per revolution; the
// fixed point
//   u* = -Q gamma z^m S d / (1 - Q (1 - gamma z^m PS)),   y* = S d (1 - Q) / (1 - Q + Q gamma z^m
//   PS)
// (Q = 1: u* = -d / P and y* = 0 at the harmonics). At n = 0 a law with an integrator has PS(1) =
// 0: rho_0 = 1, the table's mean is neither learned nor fed back (the law's integrator holds DC),
// so DC is checked only when PS(1) != 0. The check (check_learning) runs at configure time on the
// law's linear model and the plant's design model; a design that fails it is refused.
//
// Gaps (ControlInput::skipped = g > 0: samples never answered): the sector index is always the
// sample index the controller sees (k mod N), so a gap cannot shift the table against the disk. A
// gap's samples have no PES: they count as 0 in the (U1) sums that follow, the sector each would
// have taught gets no correction (raw = u_ff) and (U2) is not run for its centre, so the gap's
// sectors keep their table of the previous revolution and the learning resumes after the gap. The
// answer after a gap of any length runs (U1)-(U2) of its own sector only, plus at most
// 2 max(N, taps) stores (docs/runout_compensation.md, "Gaps").
//
// Real-time safety: the two tables are allocated at construction; update() never allocates or
// throws.
#include <complex>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "controller/harmonic_identification.hpp"
#include "controller/law.hpp"

namespace hddservo::controller {

// learning (header): the learning filter, a lead of m samples or the inverse of the nominal loop.
enum class RunoutLearning { lead, inverse };
inline const EnumNames<RunoutLearning>& runout_learning_names() {
  static const EnumNames<RunoutLearning> names{{RunoutLearning::lead, "lead"},
                                               {RunoutLearning::inverse, "inverse"}};
  return names;
}

struct RunoutCompensationParams {
  int sectors = 0;  // N: samples per revolution
  double gain =
      0.0;  // gamma: [input unit / output unit] with a lead; dimensionless with the inverse
  int filter_half_width = 0;  // h: Q has 2h + 1 taps
  // The learning filter K(z) = sum_t kernel[t] z^{kernel_first + t} on the PES (header, (U1)): a
  // lead of m samples is kernel {1} at kernel_first m; the inverse of the nominal loop is N taps
  // (load_runout_compensation).
  std::vector<double> kernel{1.0};
  int kernel_first = 0;
  int newest() const {
    return kernel_first + static_cast<int>(kernel.size()) - 1;
  }  // M: the newest error used
};

// Q(w) of the triangular learning filter at w [rad / sample].
double learning_filter_response(int half_width, double omega);

// rho_n = |Q(w_n)| |1 - gamma e^{j w_n m} PS_n| at the harmonics n = 0 .. N/2 (header). `ps(n)` is
// the process sensitivity at e^{j w_n}; a non-finite or zero PS at n = 0 (a law with an integrator)
// marks DC as not learned (rho_0 = 1, not a failure), and so does |gamma K PS| < 1e-9 at any
// harmonic (the inverse outside its band: K_n = 0, the table does not move there).
struct LearningCheck {
  std::vector<double> rho;  // per harmonic n = 0 .. N/2
  bool dc_learned = true;   // false: PS(1) = 0 (or not finite): n = 0 is marginal and not checked
  int worst_harmonic = -1;  // argmax rho_n over the checked harmonics
  double worst_rho = 0.0;
  bool converges() const { return worst_rho < 1.0; }
};
LearningCheck check_learning(const RunoutCompensationParams& p,
                             const std::function<std::complex<double>(int)>& ps);

// The table and its learning law (header). Fixed-size state; feedforward() and learn() are
// real-time safe.
class RunoutCompensator {
 public:
  // `identification`: the harmonics learned with the drive's own identified process sensitivity
  // (controller/harmonic_identification.hpp); none by default.
  explicit RunoutCompensator(const RunoutCompensationParams& p,
                             const HarmonicIdentificationParams& identification = {});
  void reset();  // an empty table
  // u_ff of sample `seq` [input unit] (sector seq mod N): the table plus the identified harmonics.
  double feedforward(int64_t seq) const noexcept {
    const size_t s = sector(seq);
    double harmonic = 0.0;
    if (harmonics_.enabled()) harmonics_.add_feedforward(static_cast<int>(s), &harmonic);
    return table_[s] + harmonic;
  }
  // The PES e_k of sample `seq` (r_k - y_k), after `skipped` samples without one (header, "Gaps":
  // their PES counts as 0 in (U1)). A sample whose PES must not teach (a seek) is learned with
  // error 0.
  // `teaches` false: a sample that must not teach (its error is passed as 0); the identified
  // harmonics drop its revolution (controller/harmonic_identification.hpp).
  void learn(int64_t seq, double error, int64_t skipped, bool teaches = true) noexcept;
  const HarmonicLearner<1>& harmonics() const { return harmonics_; }
  const std::vector<double>& table() const { return table_; }
  const std::vector<double>& weights() const { return weights_; }  // q_{-h} .. q_h
  const RunoutCompensationParams& params() const { return p_; }

 private:
  size_t sector(int64_t seq) const noexcept {
    const int64_t n = p_.sectors, s = seq % n;
    return static_cast<size_t>(s < 0 ? s + n : s);
  }
  size_t error_slot(int64_t seq) const noexcept {
    const int64_t n = static_cast<int64_t>(errors_.size()), s = seq % n;
    return static_cast<size_t>(s < 0 ? s + n : s);
  }
  void step(int64_t seq, double error) noexcept;  // (U1) and (U2) of an answered sample
  void skip(int64_t seq) noexcept;                // a gap's sample: no PES, no correction
  void learn_harmonics(int64_t seq, double error, int64_t gap, bool teaches) noexcept;
  RunoutCompensationParams p_;
  std::vector<double> table_, raw_, weights_;  // weights_[i + h] = q_i
  std::vector<double> errors_;  // the last kernel.size() PES values, errors_[seq mod size]
  HarmonicLearner<1> harmonics_;
};

// A law with run-out compensation: the inner law's output plus the table's feedforward (header).
// Learns in track following only (the inner law's mode is follow and the reference is not seeking);
// otherwise the sectors are held (no correction).
//
// Control-ahead: u_ff of sample k + 1 + h goes on the inner law's prediction for it. An inner law
// that predicts nothing (n_ahead = 0, e.g. ieej_baseline) would leave a late answer's periods to
// the plant's hold of u_k, which carries sector k's feedforward into the following sectors' periods
// (a held per-sector current is a step of up to the table's peak, a drift of tracks over a
// 19-sample run of late answers); so, when predictions are wanted, the compensated law plans
// kHeldPlan periods itself: the inner law's u_k held, as the plant would hold it, plus each
// period's own sector.
class RunoutCompensatedLaw final : public ControlLaw {
 public:
  // [samples] planned for an inner law with none: the first late period with its own sector, then
  // the hold. Short, as every planned period is 2 n_u more doubles in each control message (with 8,
  // the 26.4 kHz launch's monitor fell behind and lost a fifth of the samples).
  static constexpr int kHeldPlan = 2;
  RunoutCompensatedLaw(std::unique_ptr<ControlLaw> inner, const RunoutCompensationParams& p,
                       const HarmonicIdentificationParams& identification = {});
  std::string name() const override { return inner_->name(); }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  const ControlLaw& inner() const { return *inner_; }
  const RunoutCompensator& compensator() const { return compensator_; }

 private:
  std::unique_ptr<ControlLaw> inner_;
  RunoutCompensator compensator_;
};

// The law file's key (docs/law_files.md, "Run-out compensation"):
//   runout_compensation: { sectors: 220, learning: lead, gain: 0.001, filter_half_width: 1,
//   lead_samples: 6 } runout_compensation: { sectors: 220, learning: inverse, bands_hz: [[0,
//   2800]], gain: 0.02 }
// sectors: N (1 .. 100000; checked against the plant's servo_sectors by the scenario loader);
// learning: lead (default) or inverse; gain > 0; filter_half_width 0 .. N / 4; lead_samples 0 .. N
// / 2 (lead: m, default 0; inverse: M, default N / 2); bands_hz (inverse only, required): [lo, hi]
// pairs in [0, 1 / (2 T)]; identified_bands_hz (inverse only, optional): the harmonics 1 <= n < N /
// 2 learned with the drive's own identified PS (controller/harmonic_identification.hpp), none in
// bands_hz, with identified_gain (0, 1] (0.5), identification_prior_pes > 0 (required) and
// identification_forgetting (0, 1] (1). The inner law must have a linear loop model
// (controller/loop_model.hpp) so that the learning's convergence can be checked on the plant's
// design model; a design with rho_n >= 1 at some harmonic is refused (ConfigError naming the file,
// line, key and the harmonic). `inner` is the law built from the rest of the file.
RunoutCompensationParams load_runout_compensation(
    const Config& key, const ControlLaw& inner, const LawContext& context,
    LearningCheck* check = nullptr, HarmonicIdentificationParams* identification = nullptr);

// The law without its compensation (the law itself when it has none).
const ControlLaw& feedback_law(const ControlLaw& law);

}  // namespace hddservo::controller
