// Transport tests on LCM's in-process memq:// provider: no network at all.
#include "transport/lcm_bus.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "controller/pd_lead.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/position_t.hpp"

namespace hddservo {
namespace {

using PositionHandler = std::function<void(const hddservo::position_t*, const char*, int64_t)>;

TEST(LcmBus, RoundTripOfAFixedSizeMessageThroughThePreallocatedBuffer) {
  LcmBus bus("test", "memq://");
  int64_t got_seq = -1;
  double got_pos = 0;
  TypedSubscription<hddservo::position_t, PositionHandler> sub(
      bus, channel::position, [&](const hddservo::position_t* m, const char*, int64_t) {
        ASSERT_NE(m, nullptr);
        got_seq = m->seq;
        got_pos = m->position;
      });
  hddservo::position_t p{};
  p.seq = 42;
  p.position = 1234.5;
  ASSERT_TRUE(bus.publish(channel::position, p));
  bus.handle_timeout(100);
  EXPECT_EQ(got_seq, 42);
  EXPECT_EQ(got_pos, 1234.5);
}

// A message of another type on the channel is not decoded as a position: the handler is told
// (nullptr) and the subscription counts it.
TEST(LcmBus, WrongTypeOnAChannelIsDetectedAndCounted) {
  LcmBus bus("test", "memq://");
  int wrong = 0, right = 0;
  TypedSubscription<hddservo::position_t, PositionHandler> sub(
      bus, channel::position, [&](const hddservo::position_t* m, const char*, int64_t) {
        (m == nullptr ? wrong : right)++;
      });
  hddservo::control_t c{};
  c.seq = 1;
  c.n_u = 1;
  ASSERT_TRUE(bus.publish(channel::position, c));
  bus.handle_timeout(100);
  EXPECT_EQ(wrong, 1);
  EXPECT_EQ(right, 0);
  EXPECT_EQ(sub.decode_errors(), 1);
}

// Regression: decoding into a value-initialised message in the same function must see the decoded
// doubles (lcm-gen's coders alias doubles through int64_t*; see CMakeLists.txt,
// -fno-strict-aliasing).
TEST(LcmTypes, DecodeIntoValueInitialisedMessageSeesTheValues) {
  hddservo::position_t sent{};
  sent.seq = 7;
  sent.position = 999.9923969836909;
  std::vector<uint8_t> buf(static_cast<size_t>(sent.getEncodedSize()));
  ASSERT_GT(sent.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  hddservo::position_t got{};
  ASSERT_TRUE(transport::decode_checked(got, buf.data(), static_cast<int>(buf.size())));
  EXPECT_EQ(got.seq, 7);
  EXPECT_EQ(got.position, 999.9923969836909);
}

TEST(LcmBus, UrlWithoutTtlZeroIsRefused) {
  setenv("HDDSERVO_LCM_URL", "udpm://239.255.76.67:7667?ttl=1", 1);
  EXPECT_THROW(lcm_url(), TransportError);
  setenv("HDDSERVO_LCM_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  EXPECT_EQ(lcm_url(), "udpm://239.255.76.67:7667?ttl=0");
  unsetenv("HDDSERVO_LCM_URL");
}

// A NaN in a position message reaches the law as a bad input: it answers with zero current and a
// status, never a NaN command.
TEST(BadInput, NanPositionGivesBadInputStatusAndAFiniteOutput) {
  PlantInfo info;
  info.sample_time_s = 2e-4;
  controller::PdLeadParams p;
  p.kp = 1e-3;
  p.kd = 1e-6;
  p.sample_time_s = info.sample_time_s;
  controller::PdLeadLaw law(p);
  law.reset(0.0);
  controller::ControlInput in;
  in.measured = std::numeric_limits<double>::quiet_NaN();
  controller::ControlOutput out;
  EXPECT_EQ(law.update(in, out), controller::UpdateStatus::bad_input);
  EXPECT_EQ(out.u[0], 0.0);
  in.measured = 1.0;
  EXPECT_EQ(law.update(in, out), controller::UpdateStatus::ok);
  EXPECT_TRUE(std::isfinite(out.u[0]));
}

}  // namespace
}  // namespace hddservo
