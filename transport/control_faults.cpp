#include "transport/control_faults.hpp"

#include <limits>
#include <nlohmann/json.hpp>

namespace hddservo::transport {

ControlFaultInjector::ControlFaultInjector(const std::vector<FaultSpec>& faults, int64_t max_seq)
    : max_seq_(max_seq) {
  for (const FaultSpec& f : faults) {
    if (f.kind == FaultKind::nan_control) nan_every_ = f.every;
    if (f.kind == FaultKind::future_control) future_every_ = f.every;
  }
}

void ControlFaultInjector::apply(int64_t seq, hddservo::control_t& msg) noexcept {
  if (!active() || seq <= 0 || seq > max_seq_) return;
  if (nan_every_ > 0 && seq % nan_every_ == 0) {
    msg.u[0] = std::numeric_limits<double>::quiet_NaN();
    ++nan_sent_;
  } else if (future_every_ > 0 && seq % future_every_ == 0) {
    msg.seq += kFutureSeqOffset;
    ++future_sent_;
  }
}

std::string ControlFaultInjector::counts_json() const {
  return nlohmann::json{{"injector", "controller"},
                        {"nan_every", nan_every_},
                        {"nan_controls", nan_sent_},
                        {"future_every", future_every_},
                        {"future_controls", future_sent_},
                        {"future_offset", kFutureSeqOffset},
                        {"max_seq", max_seq_}}
      .dump();
}

}  // namespace hddservo::transport
