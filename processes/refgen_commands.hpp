#pragma once
// The refgen's non-real-time side on its LCM bus: each seek command (HDD_SEEK_COMMAND) goes to the
// node's on_seek (planning allocates: never the real-time thread's work) and is answered with a
// "seek_accepted" or "seek_rejected" event that says why; a message there of another type is
// rejected by name. The launcher's "go" event (sender kLauncher) is the real-time thread's signal
// to start streaming; once it has sent its first window it says so here and the "streaming" event
// goes out. A bad command never stops the loop.
#include <atomic>
#include <cstdint>
#include <functional>

#include "hddservo/event_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "refgen/refgen_node.hpp"
#include "transport/lcm_bus.hpp"

namespace hddservo {

class RefgenCommands {
 public:
  // Subscribes on `bus`; `node` must outlive it. lead_samples: the refgen's lead (the first window
  // is r_0 .. r_lead).
  RefgenCommands(LcmBus& bus, refgen::RefgenNode& node, int lead_samples);
  RefgenCommands(const RefgenCommands&) = delete;
  RefgenCommands& operator=(const RefgenCommands&) = delete;
  // The non-real-time thread: handles what came within timeout_ms, then the "streaming" event once.
  void handle(int timeout_ms);
  // The launcher said go (safe from any thread).
  bool go() const noexcept { return go_.load(); }
  // The real-time thread: waits (1 ms polls) until the launcher said go or a stop is requested.
  void wait_for_go() const noexcept;
  // The real-time thread: the first window has been sent.
  void streaming() noexcept { streaming_.store(true); }

 private:
  void on_command(const hddservo::seek_command_t* m);
  LcmBus& bus_;
  refgen::RefgenNode& node_;
  int lead_samples_;
  std::atomic<bool> go_{false}, streaming_{false};
  bool announced_ = false;
  TypedSubscription<hddservo::seek_command_t,
                    std::function<void(const hddservo::seek_command_t*, const char*, int64_t)>>
      commands_;
  TypedSubscription<hddservo::event_t,
                    std::function<void(const hddservo::event_t*, const char*, int64_t)>>
      events_;
};

}  // namespace hddservo
