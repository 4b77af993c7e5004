#include "processes/refgen_commands.hpp"

#include <chrono>
#include <string>
#include <thread>

#include "transport/process.hpp"
#include "transport/translators.hpp"

namespace hddservo {

RefgenCommands::RefgenCommands(LcmBus& bus, refgen::RefgenNode& node, int lead_samples)
    : bus_(bus),
      node_(node),
      lead_samples_(lead_samples),
      commands_(bus, channel::seek_command,
                [this](const hddservo::seek_command_t* m, const char*, int64_t) { on_command(m); }),
      events_(bus, channel::event, [this](const hddservo::event_t* m, const char*, int64_t) {
        if (m != nullptr && m->sender_id == kLauncher && m->kind == "go") go_ = true;
      }) {}

void RefgenCommands::handle(int timeout_ms) {
  bus_.handle_timeout(timeout_ms);
  if (!streaming_.load() || announced_) return;
  announced_ = true;
  publish_event(bus_, kRefgen, "refgen", "streaming",
                "first " + std::to_string(lead_samples_ + 1) + " references sent");
}

void RefgenCommands::wait_for_go() const noexcept {
  while (!go_.load() && !g_stop_requested)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void RefgenCommands::on_command(const hddservo::seek_command_t* m) {
  if (m == nullptr) {
    publish_event(bus_, kRefgen, "refgen", "seek_rejected",
                  std::string("a message on ") + channel::seek_command +
                      " that is not a hddservo.seek_command_t");
    return;
  }
  SeekRequest request;
  transport::from_message(*m, request);
  const refgen::SeekDecision d = node_.on_seek(request);
  publish_event(bus_, kRefgen, "refgen", d.accepted ? "seek_accepted" : "seek_rejected", d.text,
                d.start_seq, request.id);
}

}  // namespace hddservo
