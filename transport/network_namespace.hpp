#pragma once
// Network namespaces for `servo launch --split` (README, "Split launch"): the plant (the "drive")
// runs in a namespace of its own, the rest of the launch (the "host") in the launch's, and only the
// relay (processes/relay_main.cpp) has a socket in both. Each namespace has nothing but its own
// loopback, with multicast on and 224.0.0.0/4 routed to it, and LCM sends with ttl=0: no packet can
// reach any interface but a loopback (docs/network.md), and the two buses meet only in
// the relay.
#include <sys/types.h>

#include <functional>
#include <string>
#include <vector>

namespace hddservo::transport {

// Moves the calling thread (not its process's other threads) into a new network namespace and sets
// up its loopback as tools/netns_run does: lo up with multicast on, and 224.0.0.0/4 routed to lo. A
// socket keeps the namespace it was created in, so one the thread opened before still talks on the
// old one. Throws TransportError with the step that failed and errno's text (CAP_SYS_ADMIN is
// needed).
void enter_private_loopback_namespace();

// The network namespace a process is in, as the kernel names it ("net:[4026532281]"); "" if it is
// gone.
std::string network_namespace_of(pid_t pid);

// The interfaces of a process's network namespace, from /proc/PID/net/dev ({"lo"} for a private
// one).
std::vector<std::string> interfaces_of(pid_t pid);

// An O_CLOEXEC descriptor of a process's network namespace, for setns(fd, CLONE_NEWNET) in a child
// between fork and exec. While it is open the namespace outlives its processes. Throws
// TransportError.
int open_network_namespace(pid_t pid);

// Runs `make` with the calling thread in the network namespace `namespace_fd` (an
// open_network_namespace descriptor), then brings the thread back to the namespace it was in, also
// when `make` throws. What `make` opens (a socket, an LCM instance) stays in the visited namespace.
// Throws TransportError when the thread cannot enter or return.
void in_network_namespace(int namespace_fd, const std::function<void()>& make);

}  // namespace hddservo::transport
