// What the monitor takes from a run's events (transport/monitor_ingest.hpp, RunEvents): the plant's
// stop and safety report only from the plant's sender id, and the events list without run_info.
#include <gtest/gtest.h>

#include "transport/monitor_ingest.hpp"

namespace hddservo::monitor {
namespace {

EventRecord event(int32_t sender, const std::string& process, const std::string& kind,
                  const std::string& text, int64_t seq = -1) {
  return {.seq = seq,
          .ref_id = 0,
          .t_mono_ns = 0,
          .sender_id = sender,
          .process = process,
          .kind = kind,
          .text = text};
}

TEST(RunEvents, ThePlantsStopAndSafetyReportCountOnlyFromThePlantAndRunInfoIsNotListed) {
  RunEvents events;
  events.add(event(kMonitor, "monitor", "run_info", "{}"));
  events.add(event(kController, "controller", "stopped", "done", 99));
  events.add(event(kController, "controller", "safety", R"({"retracts":7})"));
  EXPECT_FALSE(events.plant_stopped);
  EXPECT_TRUE(events.safety.is_null());
  events.add(event(kPlant, "plant", "safety", R"({"retracts":1})"));
  events.add(event(kPlant, "plant", "stopped", "last sample 99", 99));
  EXPECT_TRUE(events.plant_stopped);
  EXPECT_EQ(events.safety, nlohmann::json::parse(R"({"retracts":1})"));
  EXPECT_EQ(events.list.size(), 5u);
  EXPECT_EQ(events.to_json().dump(),
            R"([{"kind":"stopped","process":"controller","seq":99,"text":"done"},)"
            R"({"kind":"safety","process":"controller","seq":-1,"text":"{\"retracts\":7}"},)"
            R"({"kind":"safety","process":"plant","seq":-1,"text":"{\"retracts\":1}"},)"
            R"({"kind":"stopped","process":"plant","seq":99,"text":"last sample 99"}])");
}

TEST(RunEvents, ASafetyReportThatDoesNotParseIsDiscarded) {
  RunEvents events;
  events.add(event(kPlant, "plant", "safety", "not json"));
  EXPECT_TRUE(events.safety.is_discarded());
}

}  // namespace
}  // namespace hddservo::monitor
