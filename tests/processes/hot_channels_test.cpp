// A loop process's hot bus from its scenario (processes/hot_channels.hpp, hot_bus_spec): the
// scenario's transport, wait policy and seed, the lockstep delivery, faults kept off the run's last
// two samples.
#include "processes/hot_channels.hpp"

#include <gtest/gtest.h>

namespace hddservo {
namespace {

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

TEST(HotBusSpec, TakesTheScenariosTransportWaitSeedAndLastFaultedSample) {
  scenario::Overrides o;
  o.duration_s = 0.5;
  o.transport = "lcm";
  o.spin_us = 3.4996;
  const scenario::ScenarioSpec spec = scenario::load_scenario(kDemo, o);
  const transport::HotBusSpec b =
      hot_bus_spec(spec, "plant", transport::HotChannel::position, false,
                   transport::parse_faults({"drop:position:0.1"}));
  EXPECT_EQ(b.kind, transport::TransportKind::lcm);
  EXPECT_EQ(b.process, "plant");
  EXPECT_EQ(b.wait.spin_ns, 3'500);
  EXPECT_EQ(b.delivery, transport::Delivery::drop_oldest);
  EXPECT_EQ(b.published, transport::HotChannel::position);
  ASSERT_EQ(b.faults.size(), 1u);
  EXPECT_EQ(b.seed, spec.seed);
  EXPECT_EQ(b.run_samples, spec.samples());
  EXPECT_EQ(b.max_faulted_seq, spec.samples() - 3);  // the last two samples stay clean
  EXPECT_EQ(hot_bus_spec(spec, "plant", transport::HotChannel::position, true).delivery,
            transport::Delivery::wait_for_lossless);
}

}  // namespace
}  // namespace hddservo
