#pragma once
// Frequency-shaped sliding mode control (Zheng, Chen & Tomizuka, sec. 2.2).
//
// The peak filter Q_f (controller/peak_filter.hpp) acts on the position error, eq. (4):
//   e_w(k+1) = A_w e_w(k) + B_w e_1(k),   e_f(k) = Q_f{e_1}(k) = C_w e_w(k) + D_w e_1(k).
// Augmented state, eqs. (5)-(7):  E(k) = [e_w; e_1; e_2],
//   E(k+1) = At E(k) + Bt (u + d) + Bta v_a,
//   At = [[A_w, B_w, 0], [0, 1, T], [0, 0, 1]],  Bt = [0; B_1; B_2],  Bta = [0; 1; 0].
// Frequency-shaped surface, eq. (3):  s(k) = Ht E(k) = e_f(k) + h2 e_2(k),  Ht = [C_w, D_w, h2].
// Control law, eq. (8):
//   u(k) = (Ht Bt)^{-1} [ (1 - qT) s(k) - Ht At E(k) - (eps T + beta) sat(s(k)/phi) ],
//   Ht Bt = D_w B_1 + h2 B_2,   Ht Bta = D_w,   beta = Ht Bt D + Ht Bta V_a,
//   Ht At E = C_w (A_w e_w + B_w e_1) + D_w (e_1 + T e_2) + h2 e_2.
// With no peaks (Q_f = 1) this is exactly SmcLaw.
//
// Configure time: the sliding-surface check of eq. (32) (controller/sliding_surface_check.hpp) and
// the boundary-layer pole; an unstable design is refused with the roots and parameters in the
// message.
//
// Adaptive variant (beyond the paper, `adaptive:` key): a PeakIdentifier runs on the PES every
// sample; every retune_interval_s, if all its stages have settled and an estimate moved by more
// than retune_threshold_hz from the filter's current peaks, a candidate filter is designed, the
// surface check (32) and the boundary-layer check are re-run, and only a stable candidate replaces
// the filter (the filter state e_w is kept). All of this is allocation-free.
#include <array>
#include <optional>
#include <vector>

#include "controller/peak_filter.hpp"
#include "controller/peak_identifier.hpp"
#include "controller/sliding_surface_check.hpp"
#include "controller/smc.hpp"

namespace hddservo::controller {

struct FssmcAdaptiveParams {
  PeakIdentifierParams identifier;
  double retune_interval_s = 0.02;   // [s]
  double retune_threshold_hz = 5.0;  // [Hz]
};

struct FssmcParams {
  SmcParams smc;
  std::vector<PeakSpec> peaks;  // may be empty (then SMC, or the adaptive start)
  double a = 0.03, b = 3.0;     // peak_filter a, b (every peak; the adaptive retunes use them too)
  double phase_deg = 0.0;       // peak_filter phase_deg (peak_filter.hpp; 0 is the paper's (20))
  bool prewarp = false;         // not in the paper: see peak_filter.hpp
  std::optional<FssmcAdaptiveParams> adaptive;
};

// SMC keys plus peak_filter: {a, b, peaks_hz: [...], prewarp} and optional adaptive: {identifier
// keys, retune_interval_s, retune_threshold_hz}; the adaptive peaks use peak_filter's a and b.
FssmcParams load_fssmc_params(const Config& c, const PlantInfo& plant);

struct RetuneEvent {
  int64_t seq = 0;
  bool accepted = false;
  int peaks = 0;
  std::array<double, kMaxPeaks> frequency_hz{};
  double worst_root = 0.0;  // max |z| of eq. (32) for the candidate
};

class FssmcLaw final : public ControlLaw {
 public:
  // Throws std::invalid_argument if more than kMaxPeaks peaks are asked for.
  explicit FssmcLaw(const FssmcParams& p);
  std::string name() const override { return p_.adaptive ? "fssmc_adaptive" : "fssmc"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  // Control-ahead (law.hpp): fills out.u_ahead / n_ahead after update() has computed u_k.
  void predict_ahead(const ControlInput& in, ControlOutput& out) noexcept;

  // Eq. (8) for a known augmented state; returns u [A]. `ew` has the filter's order.
  double control(const Vec& ew, double e1, double e2) const noexcept;
  double surface(const Vec& ew, double e1, double e2) const noexcept;
  // Advance the filter state with e_1(k): e_w <- A_w e_w + B_w e_1.
  void advance_filter(Vec& ew, double e1) const noexcept;

  const PeakFilter& filter() const { return filter_; }
  double beta() const { return beta_; }
  double HB() const { return hb_; }
  double band() const;  // Delta of eq. (11) [track]
  const FssmcParams& params() const { return p_; }
  // Eigenvalues of the nominal closed loop E(k+1) = (At - Bt (Ht Bt)^{-1} (Ht At - rho_bl Ht)) E(k)
  // with the sat in its linear region, rho_bl = 1 - qT - (eps T + beta)/phi: the boundary-layer
  // pole plus the roots of (32) (configure-time analysis; allocates).
  Eigen::VectorXcd nominal_closed_loop_poles() const;

  // Adaptive variant: the identifier and the retune log (first kMaxRetuneLog events).
  static constexpr int kMaxRetuneLog = 64;
  const PeakIdentifier* identifier() const { return p_.adaptive ? &ident_ : nullptr; }
  int retunes() const { return retunes_; }
  int refused_retunes() const { return refused_; }
  int retune_log_size() const { return std::min(log_n_, kMaxRetuneLog); }
  const RetuneEvent& retune_log(int i) const { return log_[i]; }

  // The estimator: after update(), position() is x̂_1(k+1), the position it expects next [track].
  const SmcVelocityEstimator& estimator() const { return est_; }

 private:
  void set_filter(const PeakFilter& f) noexcept;
  void try_retune(int64_t seq) noexcept;
  // A non-finite u_k: u = 0 out, the state reset at the measurement, `diverged` (the node counts
  // it).
  UpdateStatus restart(const ControlInput& in, ControlOutput& out) noexcept;

  FssmcParams p_;
  NominalErrorModel m_;
  SmcVelocityEstimator est_;
  NotchChain notch_;
  PeakFilter filter_, candidate_;
  Vec ew_, ew_ahead_;
  // The predicted e_1 of the samples after the last answer (predict_ahead), for a gap: the peak
  // filter is stepped once per sample, with these, so it keeps its phase through an overrun
  // (update()).
  double planned_e1_[kMaxAhead] = {};
  int n_planned_e1_ = 0;
  double hb_ = 0.0, beta_ = 0.0;
  // adaptive
  PeakIdentifier ident_;
  int64_t retune_every_ = 0, since_retune_ = 0;
  int retunes_ = 0, refused_ = 0, log_n_ = 0;
  std::array<RetuneEvent, kMaxRetuneLog> log_{};
};

// Boundary-layer pole check and the surface check (32); throws ConfigError at `where`.
void require_stable_fssmc(const FssmcLaw& law, const Config& where);
// Loads, checks and builds `law: fssmc` of a controller YAML.
std::unique_ptr<FssmcLaw> make_fssmc(const Config& c, const LawContext& ctx);

}  // namespace hddservo::controller
