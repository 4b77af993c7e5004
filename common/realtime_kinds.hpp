#pragma once
// The enumerated keys of a scenario's realtime: section (docs/scenarios.md), each named once. The
// scenario loader reads them into these types; the launcher, the processes, the transport library
// and the tools take the type, never the name.
#include "common/config.hpp"

namespace hddservo {

// realtime.transport, the hot channels' middleware: shm (iceoryx shared memory, one host) or lcm
// (LCM udpm multicast: multi-host, and the comparison runs).
enum class TransportKind { shm, lcm };
inline const EnumNames<TransportKind>& transport_names() {
  static const EnumNames<TransportKind> names{{TransportKind::shm, "shm"},
                                              {TransportKind::lcm, "lcm"}};
  return names;
}

// realtime.plant_clock, how the plant's clock waits for each sample (common/rt_loop.hpp): sleep
// (SCHED_FIFO, clock_nanosleep) or spin (poll the clock at SCHED_OTHER, nice -20).
enum class PlantClock { sleep, spin };
inline const EnumNames<PlantClock>& plant_clock_names() {
  static const EnumNames<PlantClock> names{{PlantClock::sleep, "sleep"},
                                           {PlantClock::spin, "spin"}};
  return names;
}

}  // namespace hddservo
