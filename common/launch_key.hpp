#pragma once
// The launch key: a random 64-bit number the launcher draws per launch (getrandom) and hands to its
// children in their environment (HDDSERVO_LAUNCH_KEY, 16 hex digits; /proc/PID/environ is readable
// by the same user only) and in LAUNCH_DIR/launch.key (mode 0600, for a replay of the run's log).
// Every hot message carries it (lcmtypes/: launch_key) and every node refuses a message with
// another key, counted as bad_key: a process outside the launch (on the loopback bus, or registered
// with the launch's RouDi) cannot know it, so it cannot steer the head with a well-formed message
// of the right sender and seq. It is an authenticity check against the launch's neighbours, not a
// secret against the launch's own user. `servo sim` and the tests that run nodes directly use key 0
// throughout.
#include <cstdint>
#include <string>

namespace hddservo {

inline constexpr const char* kLaunchKeyEnv = "HDDSERVO_LAUNCH_KEY";
inline constexpr const char* kLaunchKeyFile = "launch.key";

// A fresh key from the kernel's random source (getrandom); never 0. Throws std::runtime_error when
// the kernel gives none.
uint64_t draw_launch_key();
std::string format_launch_key(uint64_t key);  // 16 lower-case hex digits
// Parses 16 hex digits; throws std::runtime_error naming `where` and what was expected otherwise.
uint64_t parse_launch_key(const std::string& text, const std::string& where);
// The key in HDDSERVO_LAUNCH_KEY, 0 when the variable is not set (not a launch); throws when
// malformed.
uint64_t launch_key_from_environment();
// Writes DIR/launch.key (mode 0600) / reads it (nullopt-like 0 with found = false when there is
// none).
void write_launch_key_file(const std::string& dir, uint64_t key);
uint64_t read_launch_key_file(const std::string& dir, bool& found);

}  // namespace hddservo
