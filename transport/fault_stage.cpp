#include "transport/fault_stage.hpp"

#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>

#include "common/rng.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::transport {

namespace {

// The samples a message covers: reference_t's last_seq (bytes 16..23) - seq + 1, clipped to the
// run.
int64_t span_of(HotChannel channel, const uint8_t* data, int size, int64_t seq,
                int64_t run_samples) noexcept {
  if (channel != HotChannel::reference || size < 24 || seq < 0) return 1;
  const int64_t last = std::min(static_cast<int64_t>(wire_u64(data + 16)), run_samples - 1);
  return last >= seq ? last - seq + 1 : 0;
}

}  // namespace

int fault_decision(const ChannelFaultRates& rates, HotChannel channel, int64_t seq) noexcept {
  if (seq < 0 || seq > rates.max_seq) return 0;
  // One generator per channel and seq (splitmix64 of the seed mixed with the seq times the
  // golden-ratio increment and the channel): the decision of a sample depends on the seed, the
  // channel and the seq only.
  const uint64_t mix =
      static_cast<uint64_t>(seq) * 0x9e3779b97f4a7c15ULL + (static_cast<uint64_t>(channel) << 56);
  Rng rng(rates.seed ^ mix);
  const double u = rng.uniform();
  if (u < rates.drop) return 1;
  if (u < rates.drop + rates.duplicate) return 2;
  if (u < rates.drop + rates.duplicate + rates.reorder) return 3;
  return 0;
}

FaultStage::FaultStage(std::unique_ptr<LoopTransport> inner, HotChannel channel,
                       const ChannelFaultRates& rates)
    : inner_(std::move(inner)), channel_(channel), rates_(rates) {}

bool FaultStage::send(const uint8_t* data, int size) noexcept {
  const bool ok = inner_->publish_bytes(channel_, data, size);
  if (ok) ++counts_.published;
  return ok;
}

bool FaultStage::publish_bytes(HotChannel channel, const uint8_t* data, int size) noexcept {
  if (channel != channel_) return inner_->publish_bytes(channel, data, size);
  ++counts_.messages;
  if (held_size_ > 0) {  // this message is the held one's swap partner: it goes first
    const bool ok = send(data, size);
    send(held_.data(), held_size_);
    held_size_ = 0;
    ++counts_.reordered;
    counts_.reordered_samples += held_span_;
    return ok;
  }
  const int64_t seq = wire_seq(data, size);
  if (seq >= 0 && seq <= rates_.max_seq) ++counts_.eligible;
  switch (fault_decision(rates_, channel_, seq)) {
    case 1:
      ++counts_.dropped;
      counts_.dropped_samples += span_of(channel_, data, size, seq, rates_.run_samples);
      return true;
    case 2: {
      const bool ok = send(data, size);
      send(data, size);
      ++counts_.duplicated;
      counts_.duplicated_samples += span_of(channel_, data, size, seq, rates_.run_samples);
      return ok;
    }
    case 3:
      if (size > 0 && size <= static_cast<int>(held_.size())) {
        std::memcpy(held_.data(), data, static_cast<size_t>(size));
        held_size_ = size;
        held_span_ = span_of(channel_, data, size, seq, rates_.run_samples);
        return true;
      }
      return send(data, size);
    default:
      return send(data, size);
  }
}

std::string fault_counts_json(const std::string& process, const FaultStage& stage) {
  const ChannelFaultRates& r = stage.rates();
  const ChannelFaultCounts& c = stage.counts();
  static const char* const names[] = {"position", "control", "reference", "truth"};
  return nlohmann::json{{"injector", process},
                        {"channel", names[static_cast<int>(stage.channel())]},
                        {"drop", r.drop},
                        {"dup", r.duplicate},
                        {"reorder", r.reorder},
                        {"seed", r.seed},
                        {"max_seq", r.max_seq},
                        {"messages", c.messages},
                        {"eligible", c.eligible},
                        {"dropped", c.dropped},
                        {"duplicated", c.duplicated},
                        {"reordered", c.reordered},
                        {"published", c.published},
                        {"dropped_samples", c.dropped_samples},
                        {"duplicated_samples", c.duplicated_samples},
                        {"reordered_samples", c.reordered_samples}}
      .dump();
}

std::unique_ptr<LoopTransport> with_channel_faults(std::unique_ptr<LoopTransport> inner,
                                                   const std::vector<FaultSpec>& faults,
                                                   HotChannel channel, uint64_t default_seed,
                                                   int64_t max_seq, int64_t run_samples,
                                                   FaultStage*& stage) {
  stage = nullptr;
  ChannelFaultRates rates;
  rates.seed = default_seed;
  rates.max_seq = max_seq;
  rates.run_samples = run_samples;
  bool any = false, seeded = false;
  for (const FaultSpec& f : faults) {
    if (f.channel != channel) continue;
    if (f.kind == FaultKind::drop)
      rates.drop += f.rate;
    else if (f.kind == FaultKind::duplicate)
      rates.duplicate += f.rate;
    else if (f.kind == FaultKind::reorder)
      rates.reorder += f.rate;
    else
      continue;
    any = true;
    if (f.has_seed && !seeded) rates.seed = f.seed, seeded = true;
  }
  if (!any) return inner;
  auto s = std::make_unique<FaultStage>(std::move(inner), channel, rates);
  stage = s.get();
  return s;
}

}  // namespace hddservo::transport
