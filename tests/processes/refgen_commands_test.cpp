// The refgen's non-real-time side (processes/refgen_commands.hpp) on LCM's in-process memq:// bus:
// a seek command is answered by an event naming its id and why, a message of another type is
// rejected by name, only the launcher's go counts, and "streaming" is said once.
#include "processes/refgen_commands.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include "hddservo/position_t.hpp"
#include "scenario/scenario.hpp"
#include "transport/process.hpp"

namespace hddservo {
namespace {

TEST(RefgenCommands, EachCommandIsAnsweredByIdTheGoIsTheLaunchersAndStreamingIsSaidOnce) {
  const scenario::ScenarioSpec spec =
      scenario::load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml");
  const PlantDesignModel design = scenario::build_design_model(spec);
  const std::unique_ptr<refgen::SeekPlanner> planner = scenario::build_planner(spec, design);
  refgen::RefgenNode node(*planner, design.info, scenario::refgen_node_config(spec, false));
  LcmBus bus("test", "memq://");
  RefgenCommands commands(bus, node, 64);
  std::vector<hddservo::event_t> events;
  TypedSubscription<hddservo::event_t,
                    std::function<void(const hddservo::event_t*, const char*, int64_t)>>
      seen(bus, channel::event, [&](const hddservo::event_t* e, const char*, int64_t) {
        if (e != nullptr && e->sender_id == kRefgen) events.push_back(*e);
      });
  const auto handle_all = [&] {
    for (int i = 0; i < 20; ++i) commands.handle(0);
  };

  hddservo::seek_command_t cmd{};
  cmd.sender_id = kLauncher;
  cmd.seq = 7;
  cmd.start_seq = 100;
  cmd.target = 250000.0;  // the demo plant's stroke is [0, 100000] tracks
  bus.lcm().publish(channel::seek_command, &cmd);
  hddservo::position_t wrong{};
  bus.lcm().publish(channel::seek_command, &wrong);
  cmd.seq = 8;
  cmd.target = 1200.0;
  bus.lcm().publish(channel::seek_command, &cmd);
  handle_all();
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].kind, "seek_rejected");
  EXPECT_EQ(events[0].ref_id, 7);
  EXPECT_NE(events[0].text.find("outside the stroke [0, 100000]"), std::string::npos)
      << events[0].text;
  EXPECT_EQ(events[1].kind, "seek_rejected");
  EXPECT_NE(events[1].text.find("not a hddservo.seek_command_t"), std::string::npos)
      << events[1].text;
  EXPECT_EQ(events[2].kind, "seek_accepted");
  EXPECT_EQ(events[2].ref_id, 8);
  EXPECT_EQ(events[2].seq, 100);  // it starts at its start sample

  publish_event(bus, kController, "controller", "go", "");  // not the launcher's: no go
  handle_all();
  EXPECT_FALSE(commands.go());
  publish_event(bus, kLauncher, "launch", "go", "");
  handle_all();
  EXPECT_TRUE(commands.go());

  commands.streaming();
  handle_all();
  handle_all();
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[3].kind, "streaming");
  EXPECT_EQ(events[3].text, "first 65 references sent");
}

}  // namespace
}  // namespace hddservo
