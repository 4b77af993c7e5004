#include "experiments/ieej_batch.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "controller/controller_node.hpp"
#include "controller/ieej_baseline.hpp"
#include "controller/runout_compensator.hpp"
#include "plant/linear_model.hpp"
#include "plant/model.hpp"
#include "refgen/refgen_node.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

constexpr int kBatchLanes = 32;  // 30 cases padded to a multiple of the vector width
constexpr int kMaxModes = 8;     // 2x2 plant blocks (ieej_v1: 7)
constexpr int kMaxSections = 8;  // 2nd-order filter sections (the example: 4)
constexpr int kMaxCompensator = 4;
constexpr int kMaxSubsteps = 4;
constexpr int kMaxFilterHalfWidth = 64;  // run-out learning filter taps, 2 h + 1 at most

// One lane's plant: per mode m the 2x2 block, its B0 and B1 (coefficient of the delayed input) and
// C.
struct ModalPlant {
  int modes = 0;
  double a[kMaxModes][4] = {}, b0[kMaxModes][2] = {}, b1[kMaxModes][2] = {}, c[kMaxModes][2] = {};
};

// Splits the emulator's sampled model (zoh_with_input_delay: [[Ad, B1], [0, 0]], [B0; 1], [C, 0])
// into 2x2 blocks; refuses anything else, so the fast loop cannot silently run another plant.
ModalPlant modal_plant(const DiscreteStateSpace& d) {
  const int n = d.order();
  if (n % 2 != 1 || n < 3)
    throw std::invalid_argument(
        "ieej batch: expected 2M modal states plus one delay state, got order " +
        std::to_string(n));
  const int m = (n - 1) / 2, delay = n - 1;
  if (m > kMaxModes) throw std::invalid_argument("ieej batch: more than 8 modes");
  ModalPlant p;
  p.modes = m;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const bool in_block = i < delay && j < delay && i / 2 == j / 2;
      const bool delay_column = i < delay && j == delay;
      if (!in_block && !delay_column && d.A(i, j) != 0.0)
        throw std::invalid_argument("ieej batch: the sampled plant is not 2x2 block diagonal (A(" +
                                    std::to_string(i) + ", " + std::to_string(j) + ") != 0)");
    }
  if (d.B(delay) != 1.0 || d.C(delay) != 0.0 || d.D != 0.0)
    throw std::invalid_argument("ieej batch: the last state is not a one-sub-sample input delay");
  for (int k = 0; k < m; ++k) {
    const int q = 2 * k, v = q + 1;
    p.a[k][0] = d.A(q, q), p.a[k][1] = d.A(q, v), p.a[k][2] = d.A(v, q), p.a[k][3] = d.A(v, v);
    p.b0[k][0] = d.B(q), p.b0[k][1] = d.B(v);
    p.b1[k][0] = d.A(q, delay), p.b1[k][1] = d.A(v, delay);
    p.c[k][0] = d.C(q), p.c[k][1] = d.C(v);
  }
  return p;
}

// The law, shared by every lane: compensator (order <= 4) at Ts, filter sections (order 2) at Tu.
struct LinearLaw {
  int nc = 0;
  double ac[kMaxCompensator][kMaxCompensator] = {}, bc[kMaxCompensator] = {},
         cc[kMaxCompensator] = {}, dc = 0.0;
  int sections = 0;
  double sa[kMaxSections][4] = {}, sb[kMaxSections][2] = {}, sc[kMaxSections][2] = {},
         sd[kMaxSections] = {};
  double input_limit = 0.0;
  // Run-out compensation (controller/runout_compensator.hpp), shared by every lane; sectors 0:
  // none.
  int rro_sectors = 0, rro_first = 0, rro_newest = 0, rro_half_width = 0;
  double rro_gain = 0.0;
  double rro_weights[2 * kMaxFilterHalfWidth + 1] = {};
  std::vector<double> rro_kernel;                               // kappa_t, t = 0 .. taps - 1
  controller::HarmonicIdentificationParams rro_identification;  // the identified harmonics
};

}  // namespace

struct IeejBatch::Impl {
  std::vector<int> cases;
  std::vector<ModalPlant> plants;  // per case
  // ieej_baseline: the law's matrices, run in the batched kernel. Any other law: run one case at a
  // time through the controller and refgen nodes (run_any_law), its parts built anew from the
  // case's spec.
  bool linear_law = true;
  std::vector<ScenarioSpec> case_specs;
  int64_t lead_samples = 64;
  LinearLaw law;
  int substeps = 1;
  int sectors = 220;
  double sample_time_s = 0.0, track_pitch = 1.0;
  plant::PlantInfo info;  // of the first case (the disturbances need only T, n_u and the name)
};

namespace {

// Per-lane accumulators of the benchmark metrics (monitor/pes_metrics.hpp) over the kept samples.
template <int L>
struct Accumulators {
  std::vector<double> sector_sum, sector_sq;  // [sector][lane]
  double total_sum[L] = {}, total_sq[L] = {};
};

// The loop of lockstep.cpp + emulator.cpp + ieej_baseline.cpp for L lanes (one case per lane).
// Every statement is a loop over lanes with the single-lane arithmetic inside, so L = 1 and L = 32
// compute the same numbers per lane.
template <int L>
[[gnu::always_inline]] inline void loop_kernel(const ModalPlant* const* lane_plant,
                                               const LinearLaw& law, int n_u,
                                               const DisturbanceRecord& d, int64_t n, int sectors,
                                               int64_t start, int64_t revs, Accumulators<L>& acc,
                                               double* const* trace, double* rro_table,
                                               double* rro_raw, double* rro_errors,
                                               controller::HarmonicLearner<L>& harmonics) {
  const int M = lane_plant[0]->modes;
  alignas(64) double pa[kMaxModes][4][L], pb0[kMaxModes][2][L], pb1[kMaxModes][2][L],
      pc[kMaxModes][2][L];
  for (int m = 0; m < M; ++m)
    for (int l = 0; l < L; ++l) {
      for (int r = 0; r < 4; ++r) pa[m][r][l] = lane_plant[l]->a[m][r];
      for (int r = 0; r < 2; ++r)
        pb0[m][r][l] = lane_plant[l]->b0[m][r], pb1[m][r][l] = lane_plant[l]->b1[m][r],
        pc[m][r][l] = lane_plant[l]->c[m][r];
    }
  // Plant at rest at 0 (reset(0): x = rest_direction * 0), delay register 0; the law at rest at 0.
  alignas(64) double x1[kMaxModes][L] = {}, x2[kMaxModes][L] = {}, u_prev[L] = {};
  alignas(64) double xc[kMaxCompensator][L] = {}, xn1[kMaxSections][L] = {},
                     xn2[kMaxSections][L] = {};
  alignas(64) double y[L], e[L], c[L], v[L], w[L], t1[L], t2[L], ff[L], hf[L];
  const int nc = law.nc, S = law.sections;
  // Run-out compensation: rro_table / rro_raw are [sector][lane], zero at the start (the law's
  // reset). rro_errors is [slot][lane], the last `taps` PES values (slot = seq mod taps).
  const int64_t N = law.rro_sectors, newest = law.rro_newest, hw = law.rro_half_width;
  const int64_t taps = static_cast<int64_t>(law.rro_kernel.size());
  const double* kappa = law.rro_kernel.data();
  auto sector_of = [N](int64_t q) {
    const int64_t s = q % N;
    return static_cast<size_t>(s < 0 ? s + N : s);
  };
  auto slot_of = [taps](int64_t q) {
    const int64_t s = q % taps;
    return static_cast<size_t>(s < 0 ? s + taps : s);
  };
  const bool clamp = law.input_limit > 0.0;
  int sector = 0;
  int64_t kept_in_revs = revs * sectors;
  for (int64_t k = 0; k < n; ++k) {
    // y_k = position + output disturbances + sensor noise (emulator.cpp measure()).
    const double out = d.output[static_cast<size_t>(k)], noise = d.sensor[static_cast<size_t>(k)];
    for (int l = 0; l < L; ++l) y[l] = 0.0;
    for (int m = 0; m < M; ++m)
      for (int l = 0; l < L; ++l) y[l] += pc[m][0][l] * x1[m][l] + pc[m][1][l] * x2[m][l];
    for (int l = 0; l < L; ++l) y[l] = (y[l] + out) + noise;
    if (trace != nullptr)
      for (int l = 0; l < L; ++l) trace[l][k] = y[l];
    // Metrics: PES = y - 0 from sample `start` on; whole revolutions for RPE / NRPE.
    if (k >= start) {
      for (int l = 0; l < L; ++l) acc.total_sum[l] += y[l], acc.total_sq[l] += y[l] * y[l];
      if (kept_in_revs > 0) {
        double* s = &acc.sector_sum[static_cast<size_t>(sector) * L];
        double* q = &acc.sector_sq[static_cast<size_t>(sector) * L];
        for (int l = 0; l < L; ++l) s[l] += y[l], q[l] += y[l] * y[l];
        --kept_in_revs;
        if (++sector == sectors) sector = 0;
      }
    }
    if (k == n - 1) break;  // the emulator's last step moves nothing that is measured
    // Law (ieej_baseline.cpp update()): e = r - y with r = 0; c = C_c x_c + D_c e; x_c <- A_c x_c +
    // B_c e.
    for (int l = 0; l < L; ++l) e[l] = 0.0 - y[l], c[l] = 0.0;
    for (int i = 0; i < nc; ++i)
      for (int l = 0; l < L; ++l) c[l] += law.cc[i] * xc[i][l];
    for (int l = 0; l < L; ++l) c[l] += law.dc * e[l];
    {
      alignas(64) double next[kMaxCompensator][L];
      for (int i = 0; i < nc; ++i) {
        for (int l = 0; l < L; ++l) next[i][l] = 0.0;
        for (int j = 0; j < nc; ++j)
          for (int l = 0; l < L; ++l) next[i][l] += law.ac[i][j] * xc[j][l];
        for (int l = 0; l < L; ++l) next[i][l] += law.bc[i] * e[l];
      }
      for (int i = 0; i < nc; ++i)
        for (int l = 0; l < L; ++l) xc[i][l] = next[i][l];
    }
    // Run-out compensation (runout_compensator.cpp RunoutCompensatedLaw::update): u_ff of sector k
    // mod N, read before the learning; then (U1) raw[s] = u_ff[s] + gamma sum_t kappa_t e_{s +
    // first + t}, s = k - M, and (U2) u_ff[s - h] = sum_i q_i raw[s - h + i], i = -h .. h.
    if (N > 0) {
      const double* t = &rro_table[sector_of(k) * L];
      // RunoutCompensator::feedforward: the table plus the identified harmonics.
      for (int l = 0; l < L; ++l) hf[l] = 0.0;
      if (harmonics.enabled()) harmonics.add_feedforward(static_cast<int>(sector_of(k)), hf);
      for (int l = 0; l < L; ++l) ff[l] = t[l] + hf[l];
      double* slot = &rro_errors[slot_of(k) * L];
      for (int l = 0; l < L; ++l) slot[l] = e[l];
      const int64_t s = k - newest, oldest = s + law.rro_first;
      for (int l = 0; l < L; ++l) w[l] = 0.0;
      for (int64_t i = 0; i < taps; ++i) {
        const double q = kappa[i];
        const double* r = &rro_errors[slot_of(oldest + i) * L];
        for (int l = 0; l < L; ++l) w[l] += q * r[l];
      }
      const size_t learned = sector_of(s) * L;
      for (int l = 0; l < L; ++l)
        rro_raw[learned + l] = rro_table[learned + l] + law.rro_gain * w[l];
      const int64_t centre = s - hw;
      for (int l = 0; l < L; ++l) w[l] = 0.0;
      for (int64_t i = -hw; i <= hw; ++i) {
        const double q = law.rro_weights[i + hw];
        const double* r = &rro_raw[sector_of(centre + i) * L];
        for (int l = 0; l < L; ++l) w[l] += q * r[l];
      }
      double* dst = &rro_table[sector_of(centre) * L];
      for (int l = 0; l < L; ++l) dst[l] = w[l];
      // RunoutCompensator::learn_harmonics (no gaps, always following here).
      if (harmonics.enabled()) harmonics.learn(static_cast<int>(sector_of(k)), e, true);
    }
    for (int sub = 0; sub < n_u; ++sub) {
      // Filter chain at Tu on the held c_k: v_j = c_j x_j + d_j v_{j-1}, x_j <- a_j x_j + b_j
      // v_{j-1}.
      for (int l = 0; l < L; ++l) v[l] = c[l];
      for (int j = 0; j < S; ++j) {
        const double* a = law.sa[j];
        for (int l = 0; l < L; ++l) {
          w[l] = (law.sc[j][0] * xn1[j][l] + law.sc[j][1] * xn2[j][l]) + law.sd[j] * v[l];
          t1[l] = (a[0] * xn1[j][l] + a[1] * xn2[j][l]) + law.sb[j][0] * v[l];
          t2[l] = (a[2] * xn1[j][l] + a[3] * xn2[j][l]) + law.sb[j][1] * v[l];
          xn1[j][l] = t1[l], xn2[j][l] = t2[l], v[l] = w[l];
        }
      }
      if (N > 0)
        for (int l = 0; l < L; ++l) v[l] += ff[l];
      if (clamp)
        for (int l = 0; l < L; ++l) v[l] = std::clamp(v[l], -law.input_limit, law.input_limit);
      // Plant sub-sample with u + force disturbance: x_i <- A_i x_i + B1_i u_{prev} + B0_i u.
      const double f = d.input[static_cast<size_t>(k * n_u + sub)];
      for (int l = 0; l < L; ++l) v[l] = v[l] + f;
      for (int m = 0; m < M; ++m)
        for (int l = 0; l < L; ++l) {
          t1[l] = ((pa[m][0][l] * x1[m][l] + pa[m][1][l] * x2[m][l]) + pb1[m][0][l] * u_prev[l]) +
                  pb0[m][0][l] * v[l];
          t2[l] = ((pa[m][2][l] * x1[m][l] + pa[m][3][l] * x2[m][l]) + pb1[m][1][l] * u_prev[l]) +
                  pb0[m][1][l] * v[l];
          x1[m][l] = t1[l], x2[m][l] = t2[l];
        }
      for (int l = 0; l < L; ++l) u_prev[l] = v[l];
    }
  }
}

// Any law, one case: the plant and the disturbances of loop_kernel (the same statements for L = 1),
// the law driven by the controller and refgen nodes exactly as run_lockstep drives them
// (lockstep.cpp: y_k to the refgen, then to the controller, its answer applied for the period k ->
// k+1), and the emulator's handling of the answer (emulator.cpp step(): u_i = u[min(i, n - 1)], a
// non-finite value as 0, the amplifier's limit), so the numbers are those of `servo sim` up to the
// plant's summation order.
void run_any_law(const ModalPlant& p, controller::ControlLaw& law,
                 const refgen::SeekPlanner& planner, const plant::PlantInfo& info, int64_t lead,
                 const DisturbanceRecord& d, int64_t n, int sectors, int64_t start, int64_t revs,
                 Accumulators<1>& acc, double* trace) {
  const int M = p.modes, n_u = info.control_substeps;
  double x1[kMaxModes] = {}, x2[kMaxModes] = {}, u_prev = 0.0;
  // No misses in lockstep, so the plant never applies a prediction: the law need not compute them.
  controller::ControllerNode controller_node(
      law, {.samples = n, .initial_position = 0.0, .send_predictions = false});
  refgen::RefgenNode refgen_node(planner, info,
                                 {.samples = n, .initial_position = 0.0, .lead = lead});
  auto to_controller = [&](const ReferenceRun& run) { controller_node.on_reference(run); };
  refgen_node.start_streaming(to_controller);
  MeasuredPosition msg;
  msg.sender_id = kPlant;
  int sector = 0;
  int64_t kept_in_revs = revs * sectors;
  for (int64_t k = 0; k < n; ++k) {
    const double out = d.output[static_cast<size_t>(k)], noise = d.sensor[static_cast<size_t>(k)];
    double y = 0.0;
    for (int m = 0; m < M; ++m) y += p.c[m][0] * x1[m] + p.c[m][1] * x2[m];
    y = (y + out) + noise;
    if (trace != nullptr) trace[k] = y;
    if (k >= start) {
      acc.total_sum[0] += y, acc.total_sq[0] += y * y;
      if (kept_in_revs > 0) {
        acc.sector_sum[static_cast<size_t>(sector)] += y,
            acc.sector_sq[static_cast<size_t>(sector)] += y * y;
        --kept_in_revs;
        if (++sector == sectors) sector = 0;
      }
    }
    msg.seq = k;
    msg.position = y;
    refgen_node.on_position(msg, 0, to_controller);
    controller_node.on_position(msg, 0, nullptr);
    const ControlOutput& a = controller_node.answer().out;
    if (k == n - 1) break;
    const int n_in = std::max(a.n_u, 1);
    for (int sub = 0; sub < n_u; ++sub) {
      double v = a.u[std::min(sub, n_in - 1)];
      if (!std::isfinite(v)) v = 0.0;
      if (info.input_limit > 0.0) v = std::clamp(v, -info.input_limit, info.input_limit);
      v = v + d.input[static_cast<size_t>(k * n_u + sub)];
      for (int m = 0; m < M; ++m) {
        const double t1 =
            ((p.a[m][0] * x1[m] + p.a[m][1] * x2[m]) + p.b1[m][0] * u_prev) + p.b0[m][0] * v;
        const double t2 =
            ((p.a[m][2] * x1[m] + p.a[m][3] * x2[m]) + p.b1[m][1] * u_prev) + p.b0[m][1] * v;
        x1[m] = t1, x2[m] = t2;
      }
      u_prev = v;
    }
  }
}

// Two entry points, the batch one cloned for AVX2 (run-time dispatch; the same IEEE operations, no
// FMA, so both clones give the same bits).
__attribute__((target_clones("avx512f", "avx2", "default"))) void run_batch_lanes(
    const ModalPlant* const* plants, const LinearLaw& law, int n_u, const DisturbanceRecord& d,
    int64_t n, int sectors, int64_t start, int64_t revs, Accumulators<kBatchLanes>& acc,
    double* const* trace, double* rro_table, double* rro_raw, double* rro_errors,
    controller::HarmonicLearner<kBatchLanes>& harmonics) {
  loop_kernel<kBatchLanes>(plants, law, n_u, d, n, sectors, start, revs, acc, trace, rro_table,
                           rro_raw, rro_errors, harmonics);
}

void run_single_lane(const ModalPlant* const* plants, const LinearLaw& law, int n_u,
                     const DisturbanceRecord& d, int64_t n, int sectors, int64_t start,
                     int64_t revs, Accumulators<1>& acc, double* const* trace, double* rro_table,
                     double* rro_raw, double* rro_errors,
                     controller::HarmonicLearner<1>& harmonics) {
  loop_kernel<1>(plants, law, n_u, d, n, sectors, start, revs, acc, trace, rro_table, rro_raw,
                 rro_errors, harmonics);
}

// Lane l's final estimates PS_hat of the identified harmonics.
template <int L>
std::vector<std::complex<double>> identified(const controller::HarmonicLearner<L>& harmonics,
                                             int l) {
  std::vector<std::complex<double>> out;
  for (size_t h = 0; h < harmonics.params().harmonics.size(); ++h)
    out.push_back(harmonics.estimate(static_cast<int>(h), l));
  return out;
}

// Metrics of lane l from the accumulators (the definitions of monitor/pes_metrics.hpp).
template <int L>
monitor::PesMetrics finish(const Accumulators<L>& acc, int l, int sectors, int64_t kept,
                           int64_t revs, double track_pitch) {
  monitor::PesMetrics m;
  m.samples = kept;
  m.revolutions = static_cast<int>(revs);
  double lo = 1e300, hi = -1e300, var_sum = 0.0;
  for (int s = 0; s < sectors; ++s) {
    const double sum = acc.sector_sum[static_cast<size_t>(s) * L + l],
                 sq = acc.sector_sq[static_cast<size_t>(s) * L + l];
    const double rpe = sum / static_cast<double>(revs);
    lo = std::min(lo, rpe), hi = std::max(hi, rpe);
    var_sum += (sq - sum * rpe) / static_cast<double>(revs - 1);
  }
  m.rpe_pp = hi - lo;
  m.nrpe_3sigma = 3.0 * std::sqrt(var_sum / sectors);
  const double mean = acc.total_sum[l] / static_cast<double>(kept);
  m.total_3sigma =
      3.0 * std::sqrt((acc.total_sq[l] - acc.total_sum[l] * mean) / static_cast<double>(kept - 1));
  m.rms = std::sqrt(acc.total_sq[l] / static_cast<double>(kept));
  const double pct = 100.0 / track_pitch;
  m.total_3sigma_pct_tp = m.total_3sigma * pct;
  m.rpe_pp_pct_tp = m.rpe_pp * pct;
  m.nrpe_3sigma_pct_tp = m.nrpe_3sigma * pct;
  return m;
}

}  // namespace

DisturbanceRecord record_disturbances(plant::DisturbanceSet& set, int64_t n, int n_u) {
  if (n < 1 || n_u < 1 || n_u > kMaxSubsteps)
    throw std::invalid_argument("record_disturbances: bad sizes");
  set.restart();
  DisturbanceRecord r;
  r.samples = n;
  r.substeps = n_u;
  r.output.resize(static_cast<size_t>(n));
  r.sensor.resize(static_cast<size_t>(n));
  r.input.resize(static_cast<size_t>((n - 1) * n_u));
  // The emulator draws, per sample k: (k > 0) the n_u input values of the step into k, then output,
  // then sensor sources; every source has its own generator, so drawing source by source gives the
  // same numbers. Each source adds its values in blocks (Disturbance::add_to: the numbers of
  // next(), bit for bit).
  auto sum_into = [](std::vector<std::unique_ptr<plant::Disturbance>>& group,
                     std::vector<double>& dst) {
    std::fill(dst.begin(), dst.end(), 0.0);
    for (auto& src : group) src->add_to(dst.data(), dst.size());
  };
  sum_into(set.output, r.output);
  sum_into(set.sensor, r.sensor);
  sum_into(set.input, r.input);
  return r;
}

IeejBatch::IeejBatch(const ScenarioSpec& spec, const std::vector<int>& cases)
    : impl_(new Impl), spec_(spec) {
  try {
    if (cases.empty()) throw std::invalid_argument("ieej batch: no cases");
    if (!spec.seeks.empty())
      throw std::invalid_argument("ieej batch: track following only (the scenario has seeks)");
    if (spec.initial_position != 0.0)
      throw std::invalid_argument("ieej batch: initial_position must be 0");
    impl_->linear_law =
        controller::law_kind(spec.controller_config) == controller::LawKind::ieej_baseline;
    samples_ = spec.samples();
    impl_->cases = cases;
    impl_->lead_samples = spec.realtime.lead_samples;
    for (int c : cases) {
      ScenarioSpec sc = spec;
      YAML::Node node = YAML::Clone(spec.plant_config.node());
      node["variation_case"] = c;
      sc.plant_config = Config(node, spec.plant_config.file(), spec.plant_config.path());
      const ScenarioParts parts = build_parts(sc);
      const auto& model = parts.plant->model();
      impl_->plants.push_back(modal_plant(model.linear_model()));
      impl_->case_specs.push_back(sc);
      if (impl_->plants.size() == 1) {
        const plant::PlantInfo& info = model.info();
        impl_->info = info;
        impl_->substeps = info.control_substeps;
        impl_->sample_time_s = info.sample_time_s;
        impl_->track_pitch = 1.0;  // ieej_v1's output unit is the track
        if (info.output_unit != "track")
          throw std::invalid_argument("ieej batch: the plant's output unit must be track");
        impl_->sectors =
            run_info(sc, parts.plant->info(), parts.law->name(), "sim").sectors_per_revolution;
        if (impl_->sectors < 1)
          throw std::invalid_argument("ieej batch: the plant has no servo_sectors");
        impl_->law.input_limit = info.input_limit;
        if (!impl_->linear_law) continue;
        const auto* law =
            dynamic_cast<const controller::IeejBaselineLaw*>(&controller::feedback_law(*parts.law));
        if (law == nullptr)
          throw std::invalid_argument("ieej batch: expected the ieej_baseline law");
        LinearLaw& L = impl_->law;
        if (const auto* rc =
                dynamic_cast<const controller::RunoutCompensatedLaw*>(parts.law.get())) {
          const controller::RunoutCompensator& comp = rc->compensator();
          if (comp.params().filter_half_width > kMaxFilterHalfWidth)
            throw std::invalid_argument("ieej batch: run-out filter_half_width above 64");
          L.rro_sectors = comp.params().sectors;
          L.rro_first = comp.params().kernel_first;
          L.rro_newest = comp.params().newest();
          L.rro_kernel = comp.params().kernel;
          L.rro_half_width = comp.params().filter_half_width;
          L.rro_gain = comp.params().gain;
          L.rro_identification = comp.harmonics().params();
          std::copy(comp.weights().begin(), comp.weights().end(), L.rro_weights);
        }
        const DiscreteStateSpace& k = law->compensator();
        L.nc = k.order();
        if (L.nc > kMaxCompensator)
          throw std::invalid_argument("ieej batch: compensator order above 4");
        for (int i = 0; i < L.nc; ++i) {
          for (int j = 0; j < L.nc; ++j) L.ac[i][j] = k.A(i, j);
          L.bc[i] = k.B(i);
          L.cc[i] = k.C(i);
        }
        L.dc = k.D;
        const auto& sections = law->notches().section_models();
        if (static_cast<int>(sections.size()) > kMaxSections)
          throw std::invalid_argument("ieej batch: more than 8 filter sections");
        L.sections = static_cast<int>(sections.size());
        for (int j = 0; j < L.sections; ++j) {
          const DiscreteStateSpace& s = sections[static_cast<size_t>(j)];
          if (s.order() != 2)
            throw std::invalid_argument("ieej batch: filter sections must be of order 2");
          L.sa[j][0] = s.A(0, 0), L.sa[j][1] = s.A(0, 1), L.sa[j][2] = s.A(1, 0),
          L.sa[j][3] = s.A(1, 1);
          L.sb[j][0] = s.B(0), L.sb[j][1] = s.B(1);
          L.sc[j][0] = s.C(0), L.sc[j][1] = s.C(1);
          L.sd[j] = s.D;
        }
      } else if (impl_->plants.back().modes != impl_->plants.front().modes) {
        throw std::invalid_argument("ieej batch: the cases differ in their number of modes");
      }
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

IeejBatch::~IeejBatch() { delete impl_; }

size_t IeejBatch::lanes() const {
  return impl_->cases.size() == 1 || !impl_->linear_law ? 1 : kBatchLanes;
}

DisturbanceRecord IeejBatch::record() const {
  plant::DisturbanceSet set = plant::make_disturbances(spec_.disturbances, impl_->info, spec_.seed);
  return record_disturbances(set, samples_, impl_->substeps);
}

BatchResult IeejBatch::run(const DisturbanceRecord& d, const BatchOptions& o) const {
  const Impl& p = *impl_;
  if (d.samples != samples_ || d.substeps != p.substeps)
    throw std::invalid_argument("ieej batch: the disturbance record does not fit this scenario");
  const int64_t start = static_cast<int64_t>(
      std::ceil(o.drop_s / p.sample_time_s - 1e-9));  // pes_metrics' first_kept
  const int64_t kept = samples_ - start, revs = kept / p.sectors;
  if (revs < 2)
    throw std::invalid_argument("ieej batch: need at least 2 whole revolutions after the drop");
  BatchResult r;
  r.cases = p.cases;
  if (o.keep_measured)
    r.measured.assign(p.cases.size(), std::vector<double>(static_cast<size_t>(samples_)));
  const size_t n_cases = p.cases.size();
  if (!p.linear_law) {
    r.metrics.resize(n_cases);
    auto one_case = [&](size_t i) {
      Accumulators<1> acc;
      acc.sector_sum.assign(static_cast<size_t>(p.sectors), 0.0);
      acc.sector_sq.assign(static_cast<size_t>(p.sectors), 0.0);
      ScenarioParts parts = build_parts(p.case_specs[i]);  // a law at rest, as servo sim builds it
      run_any_law(p.plants[i], *parts.law, *parts.planner, parts.plant->info(), p.lead_samples, d,
                  samples_, p.sectors, start, revs, acc,
                  o.keep_measured ? r.measured[i].data() : nullptr);
      r.metrics[i] = finish(acc, 0, p.sectors, kept, revs, p.track_pitch);
    };
    const size_t workers = std::min(n_cases, static_cast<size_t>(std::max(o.threads, 1)));
    if (workers <= 1) {
      for (size_t i = 0; i < n_cases; ++i) one_case(i);
      return r;
    }
    // Each worker takes the next case; a failure is rethrown here (the first one seen).
    std::atomic<size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    std::vector<std::thread> pool;
    for (size_t w = 0; w < workers; ++w)
      pool.emplace_back([&] {
        for (size_t i = next++; i < n_cases; i = next++) {
          try {
            one_case(i);
          } catch (...) {
            const std::lock_guard<std::mutex> lock(failure_mutex);
            if (!failure) failure = std::current_exception();
          }
        }
      });
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    return r;
  }
  if (n_cases == 1) {
    Accumulators<1> acc;
    acc.sector_sum.assign(static_cast<size_t>(p.sectors), 0.0);
    acc.sector_sq.assign(static_cast<size_t>(p.sectors), 0.0);
    const ModalPlant* plants[1] = {&p.plants[0]};
    double* trace[1] = {o.keep_measured ? r.measured[0].data() : nullptr};
    std::vector<double> rro_table(static_cast<size_t>(p.law.rro_sectors), 0.0),
        rro_raw(rro_table.size(), 0.0), rro_errors(p.law.rro_kernel.size(), 0.0);
    controller::HarmonicLearner<1> harmonics(p.law.rro_identification);
    run_single_lane(plants, p.law, p.substeps, d, samples_, p.sectors, start, revs, acc,
                    o.keep_measured ? trace : nullptr, rro_table.data(), rro_raw.data(),
                    rro_errors.data(), harmonics);
    r.metrics.push_back(finish(acc, 0, p.sectors, kept, revs, p.track_pitch));
    r.identified_ps.push_back(identified(harmonics, 0));
    return r;
  }
  std::vector<double> padding(o.keep_measured ? static_cast<size_t>(samples_) : 0);
  for (size_t base = 0; base < n_cases; base += kBatchLanes) {
    Accumulators<kBatchLanes> acc;
    acc.sector_sum.assign(static_cast<size_t>(p.sectors) * kBatchLanes, 0.0);
    acc.sector_sq.assign(static_cast<size_t>(p.sectors) * kBatchLanes, 0.0);
    const ModalPlant* plants[kBatchLanes];
    double* trace[kBatchLanes];
    for (size_t l = 0; l < kBatchLanes; ++l) {
      const size_t c =
          std::min(base + l, n_cases - 1);  // pad with the last case; its extra lanes are dropped
      plants[l] = &p.plants[c];
      trace[l] = !o.keep_measured     ? nullptr
                 : base + l < n_cases ? r.measured[base + l].data()
                                      : padding.data();
    }
    std::vector<double> rro_table(static_cast<size_t>(p.law.rro_sectors) * kBatchLanes, 0.0),
        rro_raw(rro_table.size(), 0.0), rro_errors(p.law.rro_kernel.size() * kBatchLanes, 0.0);
    controller::HarmonicLearner<kBatchLanes> harmonics(p.law.rro_identification);
    run_batch_lanes(plants, p.law, p.substeps, d, samples_, p.sectors, start, revs, acc,
                    o.keep_measured ? trace : nullptr, rro_table.data(), rro_raw.data(),
                    rro_errors.data(), harmonics);
    for (size_t l = 0; l < kBatchLanes && base + l < n_cases; ++l) {
      r.metrics.push_back(finish(acc, static_cast<int>(l), p.sectors, kept, revs, p.track_pitch));
      r.identified_ps.push_back(identified(harmonics, static_cast<int>(l)));
    }
  }
  return r;
}

}  // namespace hddservo::experiments
