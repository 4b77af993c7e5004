#include "controller/controller_node.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace hddservo::controller {
namespace {

bool finite_reference(const Reference& r) noexcept {
  return std::isfinite(r.position) && std::isfinite(r.velocity) && std::isfinite(r.current) &&
         std::isfinite(r.feedforward) && std::isfinite(r.target);
}

// The first position may come late (the plant's first wake-up can skip samples): up to about a
// second of samples, never past the run.
int64_t first_seq_max(const ControllerNodeConfig& c) {
  const int64_t per_second = c.period_ns > 0 ? 1'000'000'000 / c.period_ns : 0;
  return std::min(c.samples - 1, std::max(c.window_slack, per_second));
}

// The plausibility estimator's double pole: converges in a few samples, so the estimate follows the
// head through a seek's accelerations.
constexpr double kReachObserverPole = 0.5;

}  // namespace

std::string counts_json(const ControllerNodeCounts& c, int64_t wrong_type) {
  return nlohmann::json{{"answered", c.answered},
                        {"superseded", c.superseded},
                        {"missing_references", c.missing_references},
                        {"late", c.late},
                        {"position_wrong_sender", c.position_wrong_sender},
                        {"position_not_finite", c.position_not_finite},
                        {"position_out_of_run", c.position_out_of_run},
                        {"position_old", c.position_old},
                        {"position_future", c.position_future},
                        {"position_implausible", c.position_implausible},
                        {"position_bad_key", c.position_bad_key},
                        {"reference_bad_key", c.reference_bad_key},
                        {"reference_wrong_sender", c.reference_wrong_sender},
                        {"reference_not_finite", c.reference_not_finite},
                        {"reference_out_of_run", c.reference_out_of_run},
                        {"reference_bad_range", c.reference_bad_range},
                        {"wrong_type", wrong_type}}
      .dump();
}

std::string describe(const ControllerNodeCounts& c) {
  auto n = [](int64_t v) { return std::to_string(v); };
  return "answered " + n(c.answered) + " samples, late " + n(c.late) +
         ", superseded before answered " + n(c.superseded) + ", missing references " +
         n(c.missing_references) + ", bad inputs " + n(c.bad_inputs) + ", positions refused " +
         n(c.refused_positions()) + " (future " + n(c.position_future) + ", old " +
         n(c.position_old) + ", non-finite " + n(c.position_not_finite) + ", out of run " +
         n(c.position_out_of_run) + ", wrong sender " + n(c.position_wrong_sender) +
         ", implausible " + n(c.position_implausible) + ", bad key " + n(c.position_bad_key) +
         "), references refused " + n(c.refused_references());
}

ControllerNode::ControllerNode(ControlLaw& law, const ControllerNodeConfig& config)
    : law_(law),
      config_(config),
      refs_(kReferenceTable),
      window_(config.period_ns, config.window_slack, first_seq_max(config)) {
  held_.position = held_.target = config.initial_position;
  answer_.sender_id = config.sender_id;
  answer_.launch_key = config.launch_key;
  law_.reset(config.initial_position);
  if (config.reach_acceleration > 0.0 && config.reach_input_limit > 0.0 &&
      config.sample_time_s > 0.0)
    head_.emplace(
        NominalErrorModel(config.sample_time_s, config.reach_acceleration, kReachObserverPole));
}

bool ControllerNode::reach(int64_t seq, double& centre, double& half_width) const noexcept {
  if (!head_ || head_seq_ < 0 || seq <= head_seq_) return false;
  const double t = static_cast<double>(seq - head_seq_) * config_.sample_time_s;  // n T [s]
  centre = head_position_ + head_velocity_ * t;
  half_width =
      0.5 * config_.reach_acceleration * config_.reach_input_limit * t * t + config_.reach_margin;
  if (retract_possible_) {
    const double one_minus_pole = 1.0 - kReachObserverPole;
    half_width += (config_.retract_velocity + std::abs(head_velocity_)) * t +
                  config_.reach_acceleration *
                      (config_.reach_input_limit + config_.retract_input_limit) * t * t /
                      (one_minus_pole * one_minus_pole);
  }
  return true;
}

InputVerdict ControllerNode::on_reference(const ReferenceRun& m) noexcept {
  auto refuse = [](int64_t& count, InputVerdict v) {
    ++count;
    return v;
  };
  if (m.sender_id != config_.refgen_id)
    return refuse(counts_.reference_wrong_sender, InputVerdict::wrong_sender);
  if (m.launch_key != config_.launch_key)
    return refuse(counts_.reference_bad_key, InputVerdict::bad_key);
  if (!finite_reference(m.ref))
    return refuse(counts_.reference_not_finite, InputVerdict::not_finite);
  if (m.seq < 0 || m.last_seq < m.seq)
    return refuse(counts_.reference_bad_range, InputVerdict::bad_range);
  // The refgen streams up to its lead past the last sample; nothing honest starts a table length
  // beyond.
  if (m.seq >= config_.samples + kReferenceTable)
    return refuse(counts_.reference_out_of_run, InputVerdict::out_of_run);
  // One message may cover a run of samples (a held target); the table is far longer than any useful
  // run.
  const int64_t last = std::min(m.last_seq, m.seq + kReferenceTable - 1);
  for (int64_t q = m.seq; q <= last; ++q) {
    ReferenceSlot& s = slot(q);
    s.seq = q;
    s.ref = m.ref;
  }
  return InputVerdict::accepted;
}

InputVerdict ControllerNode::on_position(const MeasuredPosition& y, int64_t now_ns,
                                         const StateMeasurement* state) noexcept {
  auto refuse = [](int64_t& count, InputVerdict v) {
    ++count;
    return v;
  };
  if (y.sender_id != config_.plant_id)
    return refuse(counts_.position_wrong_sender, InputVerdict::wrong_sender);
  if (y.launch_key != config_.launch_key)
    return refuse(counts_.position_bad_key, InputVerdict::bad_key);
  if (!std::isfinite(y.position))
    return refuse(counts_.position_not_finite, InputVerdict::not_finite);
  if (y.seq < 0 || y.seq >= config_.samples)
    return refuse(counts_.position_out_of_run, InputVerdict::out_of_run);
  switch (window_.check(y.seq, now_ns)) {
    case SeqWindow::Fit::old:
      return refuse(counts_.position_old, InputVerdict::old);
    case SeqWindow::Fit::future:
      return refuse(counts_.position_future, InputVerdict::future);
    case SeqWindow::Fit::ok:
      break;
  }
  if (double centre = 0.0, half_width = 0.0; reach(y.seq, centre, half_width)) {
    if (!(std::abs(y.position - centre) <= half_width))
      return refuse(counts_.position_implausible, InputVerdict::implausible);
    if (retract_possible_) {
      // Inside (R) itself P times in a row: the head follows the controls again.
      const double t = static_cast<double>(y.seq - head_seq_) * config_.sample_time_s;
      const bool inside = std::abs(y.position - centre) <=
                          0.5 * config_.reach_acceleration * config_.reach_input_limit * t * t +
                              config_.reach_margin;
      inside_in_a_row_ = inside ? inside_in_a_row_ + 1 : 0;
      if (inside_in_a_row_ >= kInsideToTrustAgain) retract_possible_ = false;
    }
  }
  window_.accept(y.seq, now_ns);
  if (has_pending_) ++counts_.superseded;
  pending_ = y;
  has_pending_ = true;
  pending_has_state_ = state != nullptr;
  if (state != nullptr) pending_state_ = *state;
  return InputVerdict::accepted;
}

bool ControllerNode::reference_ready() const noexcept {
  return has_pending_ && slot(pending_.seq).seq == pending_.seq;
}

const ControlAnswer& ControllerNode::answer() noexcept {
  const int64_t k = pending_.seq;
  has_pending_ = false;
  ControlInput in;
  in.seq = k;
  in.measured = pending_.position;
  in.skipped = last_answered_ >= 0 ? k - last_answered_ - 1 : 0;
  in.state = pending_has_state_ ? &pending_state_ : nullptr;
  in.predictions_wanted = config_.send_predictions;
  if (const ReferenceSlot& s = slot(k); s.seq == k) {
    held_ = s.ref;
  } else {
    in.reference_missing = true;
    ++counts_.missing_references;
  }
  in.reference = held_;
  // The references already here for k+1, k+2, ... (the refgen streams ahead), for control-ahead.
  in.ahead = ahead_;
  in.ahead_count = 0;
  for (int h = 1; h <= kMaxAhead; ++h) {
    const ReferenceSlot& s = slot(k + h);
    if (s.seq != k + h) break;
    ahead_[h - 1] = s.ref;
    in.ahead_count = h;
  }
  ControlOutput& out = answer_.out;
  out = ControlOutput{};
  // A gap of W samples or more in the answers: the plant's watchdog may have latched its retract.
  if (config_.watchdog_samples > 0 && in.skipped >= config_.watchdog_samples) might_retract();
  last_status_ = law_.update(in, out);
  if (last_status_ != UpdateStatus::ok) ++counts_.bad_inputs;
  out.n_ahead = config_.send_predictions ? std::clamp(out.n_ahead, 0, kMaxAhead) : 0;
  answer_.seq = k;
  answer_.reference = in.reference.position;
  answer_.error = in.reference.position - in.measured;
  answer_.missing_refs = static_cast<int32_t>(counts_.missing_references);
  if (head_) {
    // The head's estimate (header, (R)): through every period of the gap with what the plant
    // applied (the predictions sent, then the last of them held: law.hpp, ControlInput::skipped),
    // corrected with y_k, predicted with u_k and planned with the predictions sent, each as the
    // amplifier passes it.
    const double U = config_.reach_input_limit;
    auto applied = [&](const double* u) {
      double mean = 0.0;
      for (int i = 0; i < out.n_u; ++i) mean += std::clamp(u[i], -U, U);
      return out.n_u > 0 ? mean / out.n_u : 0.0;
    };
    if (head_seq_ < 0)
      head_->reset(in.measured);
    else
      head_->catch_up(in.skipped);
    head_->correct(in.measured);
    head_seq_ = k;
    head_position_ = head_->position();
    head_velocity_ = head_->velocity();
    head_->predict(last_status_ == UpdateStatus::ok ? applied(out.u) : 0.0);
    for (int h = 0; h < out.n_ahead; ++h) head_->plan(applied(out.u_ahead[h]));
  }
  last_answered_ = k;
  ++counts_.answered;
  return answer_;
}

void ControllerNode::sent(int64_t t_sent_ns) noexcept {
  answer_.t_sent_ns = t_sent_ns;
  const bool late = config_.period_ns > 0 && t_sent_ns > pending_.t_sample_ns + config_.period_ns;
  if (late) ++counts_.late;
  late_in_a_row_ = late ? late_in_a_row_ + 1 : 0;
  if (config_.watchdog_samples > 0 && late_in_a_row_ >= config_.watchdog_samples) might_retract();
}

void ControllerNode::might_retract() noexcept {
  retract_possible_ = true;
  inside_in_a_row_ = 0;
}

}  // namespace hddservo::controller
