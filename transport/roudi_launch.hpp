#pragma once
// A launch's own iceoryx RouDi (the shared-memory broker), started inside IPC and mount namespaces
// of its own: a private /dev/shm (the segments) and a private /tmp (iceoryx's socket and lock
// folder, fixed at build time), so two launches at once each have their own RouDi and never see
// each other's channels. The loop processes join those namespaces after loading their scenario
// (transport/shm_transport.hpp).
//
// Order matters: RouDi must outlive every application registered with it (it asserts when an
// application dies before it is told), so the launcher stops the loop processes and the bridge
// first.
#include <sys/types.h>

#include <functional>
#include <string>

namespace hddservo {

struct RoudiNamespace {
  pid_t pid = -1;  // RouDi itself, the holder of the namespaces
};

// The memory pools (chunk sizes include iceoryx's chunk header): positions and references (under
// 128 bytes) in 256-byte chunks, controls (94 + 8 n_ahead n_u bytes) in 512, truth batches (1,272)
// in 2048; enough chunks for every subscriber queue (256) of every channel to be full at once.
std::string roudi_config_toml();

// Writes DIR/roudi.toml and starts `iox-roudi` (log in DIR/roudi.log) in new IPC and mount
// namespaces. Throws std::runtime_error when it cannot be started.
RoudiNamespace start_roudi(const std::string& out_dir);

// Waits until RouDi's socket exists in its namespace; false on timeout or when `died()` says it
// ended.
bool wait_roudi_ready(const RoudiNamespace& roudi, double timeout_s,
                      const std::function<bool()>& died);

}  // namespace hddservo
