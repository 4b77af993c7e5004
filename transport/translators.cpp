#include "transport/translators.hpp"

#include <algorithm>

namespace hddservo::transport {

void to_message(const MeasuredPosition& s, hddservo::position_t& m) noexcept {
  m.seq = s.seq;
  m.sender_id = s.sender_id;
  m.t_mono_ns = s.t_sent_ns;
  m.t_sample_ns = s.t_sample_ns;
  m.position = s.position;
  m.misses = s.misses;
  m.launch_key = static_cast<int64_t>(s.launch_key);
}

void from_message(const hddservo::position_t& m, MeasuredPosition& s) noexcept {
  s.seq = m.seq;
  s.sender_id = m.sender_id;
  s.t_sent_ns = m.t_mono_ns;
  s.t_sample_ns = m.t_sample_ns;
  s.position = m.position;
  s.misses = m.misses;
  s.launch_key = static_cast<uint64_t>(m.launch_key);
}

void to_message(const ControlAnswer& s, hddservo::control_t& m) noexcept {
  const ControlOutput& o = s.out;
  m.seq = s.seq;
  m.sender_id = s.sender_id;
  m.t_mono_ns = s.t_sent_ns;
  m.launch_key = static_cast<int64_t>(s.launch_key);
  m.n_u = static_cast<int8_t>(o.n_u);
  for (int i = 0; i < kMaxSubsteps; ++i) m.u[i] = i < o.n_u ? o.u[i] : 0.0;
  // Only the predictions the law made go out (lean on the hot path); a size outside the protocol's
  // is sent as none, so nothing is read outside o.u_ahead. m.u_ahead has kMaxAheadValues reserved
  // (reserve_arrays), so the resize does not allocate.
  const bool sizes_ok =
      o.n_u >= 1 && o.n_u <= kMaxSubsteps && o.n_ahead >= 0 && o.n_ahead <= kMaxAhead;
  const int n_ahead = sizes_ok ? o.n_ahead : 0;
  m.n_ahead = static_cast<int8_t>(n_ahead);
  m.n_ahead_values = static_cast<int16_t>(n_ahead * o.n_u);
  m.u_ahead.resize(static_cast<size_t>(m.n_ahead_values));
  for (int h = 0; h < n_ahead; ++h)
    for (int i = 0; i < o.n_u; ++i) m.u_ahead[static_cast<size_t>(h * o.n_u + i)] = o.u_ahead[h][i];
  m.reference = s.reference;
  m.error = s.error;
  m.mode = static_cast<int8_t>(o.mode);
  m.saturated = o.saturated ? 1 : 0;
  m.missing_refs = s.missing_refs;
}

void from_message(const hddservo::control_t& m, ControlAnswer& s) noexcept {
  ControlOutput& o = s.out;
  s.seq = m.seq;
  s.sender_id = m.sender_id;
  s.t_sent_ns = m.t_mono_ns;
  s.launch_key = static_cast<uint64_t>(m.launch_key);
  o.n_u = m.n_u;
  std::copy(std::begin(m.u), std::end(m.u), o.u);
  // u_ahead holds n_ahead predictions of n_u sub-samples each. Sizes that disagree are passed on as
  // an n_ahead the node refuses (bad_size), and nothing is read outside either array.
  const bool sizes_ok = m.n_u >= 1 && m.n_u <= kMaxSubsteps && m.n_ahead >= 0 &&
                        m.n_ahead <= kMaxAhead && m.n_ahead_values == m.n_ahead * m.n_u &&
                        m.u_ahead.size() == static_cast<size_t>(m.n_ahead_values);
  o.n_ahead = sizes_ok ? m.n_ahead : (m.n_ahead >= 0 && m.n_ahead <= kMaxAhead ? -1 : m.n_ahead);
  for (int h = 0; h < kMaxAhead; ++h)
    for (int i = 0; i < kMaxSubsteps; ++i)
      o.u_ahead[h][i] = sizes_ok && h < m.n_ahead && i < m.n_u
                            ? m.u_ahead[static_cast<size_t>(h * m.n_u + i)]
                            : 0.0;
  o.mode = static_cast<LawMode>(m.mode);
  o.saturated = m.saturated != 0;
  s.reference = m.reference;
  s.error = m.error;
  s.missing_refs = m.missing_refs;
}

void to_message(const ReferenceRun& s, hddservo::reference_t& m) noexcept {
  m.seq = s.seq;
  m.last_seq = s.last_seq;
  m.sender_id = s.sender_id;
  m.t_mono_ns = s.t_sent_ns;
  m.launch_key = static_cast<int64_t>(s.launch_key);
  m.seek_id = s.ref.seek_id;
  m.position = s.ref.position;
  m.velocity = s.ref.velocity;
  m.current = s.ref.current;
  m.feedforward = s.ref.feedforward;
  m.target = s.ref.target;
  m.seeking = s.ref.seeking ? 1 : 0;
}

void from_message(const hddservo::reference_t& m, ReferenceRun& s) noexcept {
  s.seq = m.seq;
  s.last_seq = m.last_seq;
  s.sender_id = m.sender_id;
  s.t_sent_ns = m.t_mono_ns;
  s.launch_key = static_cast<uint64_t>(m.launch_key);
  s.ref.seek_id = m.seek_id;
  s.ref.position = m.position;
  s.ref.velocity = m.velocity;
  s.ref.current = m.current;
  s.ref.feedforward = m.feedforward;
  s.ref.target = m.target;
  s.ref.seeking = m.seeking != 0;
}

void to_message(const SeekRequest& s, hddservo::seek_command_t& m) noexcept {
  m.seq = s.id;
  m.sender_id = s.sender_id;
  m.start_seq = s.start_seq;
  m.target = s.target;
}

void from_message(const hddservo::seek_command_t& m, SeekRequest& s) noexcept {
  s.id = m.seq;
  s.sender_id = m.sender_id;
  s.start_seq = m.start_seq;
  s.target = m.target;
}

hddservo::plant_truth_t* TruthBatcher::add(int64_t k, const plant::PlantSample& s,
                                           double measured_position, int64_t previous_seq,
                                           const ControlAnswer* answer) noexcept {
  hddservo::plant_truth_t* done = nullptr;
  if (msg_.n > 0 && (msg_.n == kBatch || msg_.seq + msg_.n != k)) done = flush();
  if (msg_.n == 0) {
    msg_.seq = k;
    msg_.previous_seq = previous_seq;
  }
  const int i = msg_.n++;
  msg_.true_position[i] = s.true_position;
  msg_.velocity[i] = s.velocity;
  msg_.applied_u[i] = s.applied_u;
  msg_.sensor_noise[i] = s.sensor_noise;
  msg_.output_disturbance[i] = s.output_disturbance;
  msg_.input_disturbance[i] = s.input_disturbance;
  msg_.control_missed[i] = s.control_missed ? 1 : 0;
  msg_.measured_position[i] = measured_position;
  msg_.answered[i] = answer != nullptr ? 1 : 0;
  msg_.answer_u0[i] = answer != nullptr ? answer->out.u[0] : 0.0;
  msg_.answer_reference[i] = answer != nullptr ? answer->reference : 0.0;
  msg_.answer_mode[i] =
      static_cast<int8_t>(answer != nullptr ? static_cast<int>(answer->out.mode) : 0);
  msg_.answer_saturated[i] = answer != nullptr && answer->out.saturated ? 1 : 0;
  return done;
}

hddservo::plant_truth_t* TruthBatcher::flush() noexcept {
  if (msg_.n == 0) return nullptr;
  out_ = msg_;
  msg_.n = 0;
  return &out_;
}

}  // namespace hddservo::transport
