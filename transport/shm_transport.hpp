#pragma once
// The hot channels over iceoryx shared memory (Debian's libiceoryx-posh 2.0.3 and its iox-roudi
// daemon). Only loop_transport.cpp includes this: iceoryx stays behind LoopTransport, replaceable
// (iceoryx2, a project-owned ring) without touching a node or a main.
#include <memory>
#include <string>

#include "transport/loop_transport.hpp"

namespace hddservo::transport {

// The environment variable through which the launcher names the process that holds the launch's IPC
// and mount namespaces (RouDi itself): a private /dev/shm and /tmp (iceoryx's socket folder, fixed
// at build time to /tmp/), so two launches never meet in one RouDi.
inline constexpr const char* kShmNamespaceEnv = "HDDSERVO_SHM_NAMESPACE_PID";

// Joins the launch's namespaces when the variable is set, then registers with RouDi as
// "hdd_<process>". Throws TransportError when RouDi is not there (instead of iceoryx's wait of a
// minute).
void prepare_shm_process(const std::string& process);

std::unique_ptr<LoopTransport> make_shm_transport(WaitPolicy wait,
                                                  Delivery delivery = Delivery::drop_oldest);

// A path to `dir` that still reaches it after the process has joined the launch's mount namespace,
// whose private /tmp hides whatever was under /tmp: "/proc/self/fd/N" of a descriptor opened now
// (kept open for the life of the process). For a process that writes files after joining (the
// monitor). Throws TransportError when the folder cannot be opened.
std::string pin_directory(const std::string& dir);

}  // namespace hddservo::transport
