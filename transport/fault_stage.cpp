#include "transport/fault_stage.hpp"

#include <cstring>
#include <nlohmann/json.hpp>

#include "common/rng.hpp"

namespace hddservo::transport {

namespace {

// Every hot message starts with its int64 seq, big-endian, after the 8-byte fingerprint (LCM encoding).
int64_t seq_of(const uint8_t* data, int size) noexcept {
  if (size < 16) return -1;
  uint64_t v = 0;
  for (int i = 8; i < 16; ++i) v = (v << 8) | data[i];
  return static_cast<int64_t>(v);
}

}  // namespace

int fault_decision(const ChannelFaultRates& rates, int64_t seq) noexcept {
  if (seq < 0 || seq > rates.max_seq) return 0;
  // One generator per seq (splitmix64 of seed + seq times the golden-ratio increment): the decision of a
  // sample depends on the seed and the seq only.
  Rng rng(rates.seed ^ (static_cast<uint64_t>(seq) * 0x9e3779b97f4a7c15ULL));
  const double u = rng.uniform();
  if (u < rates.drop) return 1;
  if (u < rates.drop + rates.duplicate) return 2;
  if (u < rates.drop + rates.duplicate + rates.reorder) return 3;
  return 0;
}

FaultStage::FaultStage(std::unique_ptr<LoopTransport> inner, HotChannel channel, const ChannelFaultRates& rates)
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
    return ok;
  }
  const int64_t seq = seq_of(data, size);
  if (seq >= 0 && seq <= rates_.max_seq) ++counts_.eligible;
  switch (fault_decision(rates_, seq)) {
    case 1:
      ++counts_.dropped;
      return true;
    case 2: {
      const bool ok = send(data, size);
      send(data, size);
      ++counts_.duplicated;
      return ok;
    }
    case 3:
      if (size > 0 && size <= static_cast<int>(held_.size())) {
        std::memcpy(held_.data(), data, static_cast<size_t>(size));
        held_size_ = size;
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
  return nlohmann::json{{"injector", process},       {"channel", names[static_cast<int>(stage.channel())]},
                        {"drop", r.drop},            {"dup", r.duplicate},
                        {"reorder", r.reorder},      {"seed", r.seed},
                        {"max_seq", r.max_seq},      {"messages", c.messages},
                        {"eligible", c.eligible},    {"dropped", c.dropped},
                        {"duplicated", c.duplicated}, {"reordered", c.reordered},
                        {"published", c.published}}
      .dump();
}

std::unique_ptr<LoopTransport> with_channel_faults(std::unique_ptr<LoopTransport> inner,
                                                   const std::vector<FaultSpec>& faults, HotChannel channel,
                                                   uint64_t default_seed, int64_t max_seq, FaultStage*& stage) {
  stage = nullptr;
  ChannelFaultRates rates;
  rates.seed = default_seed;
  rates.max_seq = max_seq;
  bool any = false, seeded = false;
  for (const FaultSpec& f : faults) {
    if (f.channel != channel) continue;
    if (f.kind == FaultKind::drop) rates.drop += f.rate;
    else if (f.kind == FaultKind::duplicate) rates.duplicate += f.rate;
    else if (f.kind == FaultKind::reorder) rates.reorder += f.rate;
    else continue;
    any = true;
    if (f.has_seed && !seeded) rates.seed = f.seed, seeded = true;
  }
  if (!any) return inner;
  auto s = std::make_unique<FaultStage>(std::move(inner), channel, rates);
  stage = s.get();
  return s;
}

}  // namespace hddservo::transport
