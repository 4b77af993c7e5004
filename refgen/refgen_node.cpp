#include "refgen/refgen_node.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include "common/format.hpp"

namespace hddservo::refgen {
namespace {

int64_t first_seq_max(const RefgenNodeConfig& c) {
  const int64_t per_second = c.period_ns > 0 ? 1'000'000'000 / c.period_ns : 0;
  return std::min(c.samples - 1, std::max(c.window_slack, per_second));
}

}  // namespace

std::string check_seek_target(const PlantInfo& plant, double target) {
  if (!std::isfinite(target)) return "the target is not a finite number";
  if (target < 0.0 || target > plant.last_track)
    return "target " + format_exact(target) + " " + plant.output_unit +
           " is outside the stroke [0, " + format_exact(plant.last_track) + "] of plant " +
           plant.name;
  return "";
}

std::string describe(const RefgenNodeCounts& c) {
  auto n = [](int64_t v) { return std::to_string(v); };
  return "accepted " + n(c.seeks_accepted) + " seeks, rejected " + n(c.seeks_refused) +
         ", positions refused " + n(c.wrong_sender + c.old + c.future + c.bad_key) + " (future " +
         n(c.future) + ", old " + n(c.old) + ", wrong sender " + n(c.wrong_sender) + ", bad key " +
         n(c.bad_key) + "), samples passed during a stall " + n(c.resumed_after_stall);
}

RefgenNode::RefgenNode(const SeekPlanner& planner, const PlantInfo& plant,
                       const RefgenNodeConfig& config)
    : planner_(planner),
      plant_(plant),
      config_(config),
      streamer_(config.initial_position),
      window_(config.period_ns, config.window_slack, first_seq_max(config)) {
  run_.sender_id = config.sender_id;
}

SeekDecision RefgenNode::on_seek(const SeekRequest& m) {
  SeekDecision d;
  const std::string name = "seek " + std::to_string(m.id);
  auto refuse = [&](const std::string& why) {
    counts_.seeks_refused.fetch_add(1, std::memory_order_relaxed);
    d.text = name + " refused: " + why;
    return d;
  };
  if (const std::string why = check_seek_target(plant_, m.target); !why.empty()) return refuse(why);
  PlannedSeek* slot = streamer_.acquire_slot();
  if (slot == nullptr)
    return refuse(std::to_string(ReferenceStreamer::kPoolSize) + " seeks already queued");
  const int64_t horizon = next_unstreamed();
  slot->id = m.id;
  slot->start_seq = m.start_seq < 0 ? horizon : std::max(m.start_seq, horizon);
  slot->from = streamer_.planning_origin();
  slot->to = m.target;
  try {
    planner_.plan(slot->from, slot->to, slot->samples);
  } catch (const std::exception& e) {
    streamer_.release_slot(slot);
    return refuse(e.what());
  }
  streamer_.submit(slot);
  counts_.seeks_accepted.fetch_add(1, std::memory_order_relaxed);
  d.accepted = true;
  d.start_seq = slot->start_seq;
  d.samples = static_cast<int64_t>(slot->samples.size());
  d.from = slot->from;
  d.text =
      name + " from " + format_number(slot->from) + " to " + format_number(slot->to) +
      " starts at sample " + std::to_string(slot->start_seq) + ", " +
      std::to_string(slot->samples.size()) + " samples" +
      (m.start_seq >= 0 && slot->start_seq != m.start_seq ? " (later than asked: already streamed)"
                                                          : "");
  return d;
}

}  // namespace hddservo::refgen
