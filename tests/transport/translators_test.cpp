// The message <-> signal translators (transport/translators.hpp): every field survives a round trip
// through the LCM encoding bit for bit, a message of another type does not decode, NaN passes
// through for the node to refuse, sizes outside their arrays are passed through unchanged (never
// used to index), and truth batches split at gaps.
#include "transport/translators.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "plant/plant_node.hpp"

namespace hddservo::transport {
namespace {

template <typename Msg>
Msg through_bytes(const Msg& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  Msg out{};
  EXPECT_TRUE(decode_checked(out, buf.data(), static_cast<int>(buf.size())));
  return out;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A plant node on the double integrator that has published sample 0: the receiver that judges a
// translated control.
struct PlantAtSampleZero {
  PlantAtSampleZero() { node.on_tick(0); }
  std::unique_ptr<plant::PlantModel> model = plant::make_plant_model(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml"));
  PlantInfo info = model->info();
  plant::PlantEmulator emulator{std::move(model), plant::make_disturbances(std::nullopt, info, 1)};
  plant::PlantNode node{emulator, {.samples = 10}};
};

TEST(Translators, PositionRoundTripsBitForBit) {
  const MeasuredPosition in{.seq = 123456789012,
                            .sender_id = kPlant,
                            .t_sent_ns = 77,
                            .t_sample_ns = 55,
                            .position = 1000.0 + 1.0 / 3.0,
                            .misses = 4};
  hddservo::position_t m{};
  to_message(in, m);
  MeasuredPosition out;
  from_message(through_bytes(m), out);
  EXPECT_EQ(out.seq, in.seq);
  EXPECT_EQ(out.sender_id, in.sender_id);
  EXPECT_EQ(out.t_sent_ns, in.t_sent_ns);
  EXPECT_EQ(out.t_sample_ns, in.t_sample_ns);
  EXPECT_TRUE(same_bits(out.position, in.position));
  EXPECT_EQ(out.misses, in.misses);
}

// The launch key (common/launch_key.hpp) crosses every hot message unchanged, all 64 bits, at the
// byte offset message_arrays.hpp states (bytes 28..35, big-endian; reference_t 8 later, after
// last_seq), and into the truth batch.
TEST(Translators, TheLaunchKeyCrossesEveryHotMessageAtItsWireOffset) {
  const uint64_t key = 0xfedcba9876543210ull;
  auto wire_key = [](const auto& m, int after = 0) {
    std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return wire_u64(b.data() + kWireKeyOffset + after);
  };
  MeasuredPosition y;
  y.launch_key = key;
  hddservo::position_t pm{};
  to_message(y, pm);
  EXPECT_EQ(wire_key(pm), key);
  MeasuredPosition y2;
  from_message(through_bytes(pm), y2);
  EXPECT_EQ(y2.launch_key, key);
  ControlAnswer a;
  a.launch_key = key;
  hddservo::control_t cm{};
  transport::reserve_arrays(cm);
  to_message(a, cm);
  EXPECT_EQ(wire_key(cm), key);
  ControlAnswer a2;
  from_message(through_bytes(cm), a2);
  EXPECT_EQ(a2.launch_key, key);
  ReferenceRun r;
  r.launch_key = key;
  hddservo::reference_t rm{};
  to_message(r, rm);
  EXPECT_EQ(wire_key(rm, 8), key);
  ReferenceRun r2;
  from_message(through_bytes(rm), r2);
  EXPECT_EQ(r2.launch_key, key);
  TruthBatcher truth(kPlant, key);
  EXPECT_EQ(wire_key(truth.message()), key);
}

TEST(Translators, ControlRoundTripsWithItsPredictionsAndZeroesWhatIsNotValid) {
  ControlAnswer in;
  in.seq = 9;
  in.sender_id = kController;
  in.t_sent_ns = 3;
  in.out.n_u = 2;
  in.out.u[0] = 0.1;
  in.out.u[1] = -0.2;
  in.out.u[2] = 99.0;  // beyond n_u: not sent
  in.out.n_ahead = 3;
  for (int h = 0; h < kMaxAhead; ++h)
    for (int i = 0; i < kMaxSubsteps; ++i) in.out.u_ahead[h][i] = 0.01 * (h * 10 + i + 1);
  in.out.mode = LawMode::settle;
  in.out.saturated = true;
  in.reference = 5.5;
  in.error = -0.25;
  in.missing_refs = 2;
  hddservo::control_t m{};
  to_message(in, m);
  ControlAnswer out;
  from_message(through_bytes(m), out);
  EXPECT_EQ(out.seq, 9);
  EXPECT_EQ(out.out.n_u, 2);
  EXPECT_TRUE(same_bits(out.out.u[0], 0.1));
  EXPECT_TRUE(same_bits(out.out.u[1], -0.2));
  EXPECT_EQ(out.out.u[2], 0.0);
  EXPECT_EQ(out.out.n_ahead, 3);
  for (int h = 0; h < kMaxAhead; ++h)
    for (int i = 0; i < kMaxSubsteps; ++i)
      EXPECT_EQ(out.out.u_ahead[h][i], h < 3 && i < 2 ? in.out.u_ahead[h][i] : 0.0)
          << h << "," << i;
  EXPECT_EQ(out.out.mode, LawMode::settle);
  EXPECT_TRUE(out.out.saturated);
  EXPECT_EQ(out.reference, 5.5);
  EXPECT_EQ(out.error, -0.25);
  EXPECT_EQ(out.missing_refs, 2);
}

TEST(Translators, ReferenceAndSeekRoundTrip) {
  ReferenceRun in;
  in.seq = 10;
  in.last_seq = 20;
  in.sender_id = kRefgen;
  in.ref = {.position = 1.5,
            .velocity = 2.5,
            .current = 0.5,
            .feedforward = -0.125,
            .target = 7.0,
            .seeking = true,
            .seek_id = 3};
  hddservo::reference_t m{};
  to_message(in, m);
  ReferenceRun out;
  from_message(through_bytes(m), out);
  EXPECT_EQ(out.seq, 10);
  EXPECT_EQ(out.last_seq, 20);
  EXPECT_EQ(out.ref.position, 1.5);
  EXPECT_EQ(out.ref.velocity, 2.5);
  EXPECT_EQ(out.ref.current, 0.5);
  EXPECT_EQ(out.ref.feedforward, -0.125);
  EXPECT_EQ(out.ref.target, 7.0);
  EXPECT_TRUE(out.ref.seeking);
  EXPECT_EQ(out.ref.seek_id, 3);
  const SeekRequest seek{.id = 4, .sender_id = kLauncher, .start_seq = -1, .target = 250.0};
  hddservo::seek_command_t c{};
  to_message(seek, c);
  SeekRequest back;
  from_message(through_bytes(c), back);
  EXPECT_EQ(back.id, 4);
  EXPECT_EQ(back.sender_id, kLauncher);
  EXPECT_EQ(back.start_seq, -1);
  EXPECT_EQ(back.target, 250.0);
}

TEST(Translators, AMessageOfAnotherTypeDoesNotDecode) {
  hddservo::position_t p{};
  std::vector<uint8_t> buf(static_cast<size_t>(p.getEncodedSize()));
  p.encode(buf.data(), 0, static_cast<int>(buf.size()));
  hddservo::control_t c{};
  EXPECT_FALSE(
      decode_checked(c, buf.data(), static_cast<int>(buf.size())));  // fingerprint mismatch
}

TEST(Translators, NaNAndOutOfRangeSizesPassThroughForTheNodeToRefuse) {
  hddservo::control_t m{};
  m.seq = 0;
  m.sender_id = kController;
  m.n_u = 100;  // outside u[4]
  m.n_ahead = -3;
  m.u[0] = std::numeric_limits<double>::quiet_NaN();
  ControlAnswer out;
  from_message(through_bytes(m), out);
  EXPECT_EQ(out.out.n_u, 100);
  EXPECT_EQ(out.out.n_ahead, -3);
  EXPECT_TRUE(std::isnan(out.out.u[0]));
  // The plant node then refuses it by its size, before it looks at the values.
  PlantAtSampleZero plant;
  plant::PlantNode& node = plant.node;
  EXPECT_EQ(node.on_control(out), plant::ControlVerdict::bad_size);
  out.out.n_u = 1;
  out.out.n_ahead = 0;
  EXPECT_EQ(node.on_control(out), plant::ControlVerdict::not_finite);
}

TEST(Translators, TruthBatchesHoldConsecutiveSamplesAndSplitAtAGap) {
  TruthBatcher b(kPlant);
  plant::PlantSample s;
  int published = 0;
  int64_t first_seqs[4] = {};
  auto take = [&](hddservo::plant_truth_t* m) {
    if (m != nullptr) first_seqs[published++] = m->seq;
  };
  hddservo::plant_truth_t first{};
  for (int64_t k = 0; k < 30; ++k) {
    s.true_position = static_cast<double>(k);
    s.measured = -1.0;  // what the sensor's fault stage replaced: the batch carries what went out
    ControlAnswer answer;  // the control answering k - 1, as the plant had it at k's tick
    answer.seq = k - 1;
    answer.out.u[0] = 0.01 * static_cast<double>(k);
    answer.reference = 7.0;
    answer.out.mode = LawMode::seek;
    answer.out.saturated = k == 5;
    if (hddservo::plant_truth_t* m =
            b.add(k, s, 0.5 * static_cast<double>(k), k - 1, k % 4 == 2 ? nullptr : &answer)) {
      first = *m;
      take(m);
    }
  }
  EXPECT_EQ(published, 1);  // 0 .. 24 went out when 25 came
  for (int i = 0; i < 25; ++i) {
    EXPECT_EQ(first.measured_position[i], 0.5 * i) << i;
    EXPECT_EQ(first.answered[i], i % 4 == 2 ? 0 : 1) << "a deadline miss carries no answer: " << i;
    EXPECT_EQ(first.answer_u0[i], i % 4 == 2 ? 0.0 : 0.01 * i) << i;
    EXPECT_EQ(first.answer_reference[i], i % 4 == 2 ? 0.0 : 7.0) << i;
    EXPECT_EQ(first.answer_mode[i], i % 4 == 2 ? 0 : static_cast<int>(LawMode::seek)) << i;
    EXPECT_EQ(first.answer_saturated[i], i == 5 ? 1 : 0) << i;
  }
  EXPECT_EQ(first.previous_seq, -1) << "sample 0 follows none";
  take(b.add(40, s, 20.0, 29, nullptr));  // a gap (30 .. 39 skipped) closes 25 .. 29
  EXPECT_EQ(published, 2);
  hddservo::plant_truth_t* last = b.flush();
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->seq, 40);
  EXPECT_EQ(last->n, 1);
  EXPECT_EQ(last->previous_seq, 29) << "after the gap, entry 0 answers the last sample published";
  EXPECT_EQ(b.flush(), nullptr);
  EXPECT_EQ(first_seqs[0], 0);
  EXPECT_EQ(first_seqs[1], 25);
}

// Every field of the truth batch, every entry, through TruthBatcher and the LCM encoding: each
// sample's values are distinct and none is a default, so a field copied from the wrong source,
// entry or sample, or not at all, differs. Samples 100 .. 124 (one full batch); sample k's answer
// is absent when k % 5 == 3.
plant::PlantSample truth_sample(int64_t k) {
  plant::PlantSample s;
  const double x = static_cast<double>(k);
  s.seq = k;
  s.measured = -7.0;  // what went out is passed separately (after the sensor's fault stage)
  s.true_position = 1000.0 + 0.125 * x;
  s.velocity = -3.0e4 + 17.0 * x;
  s.applied_u = 0.01 * x - 0.3;
  s.sensor_noise = 1e-3 * x;
  s.output_disturbance = -2e-3 * x;
  s.input_disturbance = 5e-4 * x + 1e-5;
  s.control_missed = k % 3 == 1;
  return s;
}

ControlAnswer truth_answer(int64_t k) {
  ControlAnswer a;
  a.seq = k - 1;
  a.out.u[0] = 0.2 - 0.003 * static_cast<double>(k);
  a.out.u[1] = 99.0;  // only u[0] rides in the batch
  a.reference = 2000.0 + static_cast<double>(k);
  a.out.mode = k % 2 == 0 ? LawMode::seek : LawMode::follow;
  a.out.saturated = k % 4 == 0;
  return a;
}

TEST(Translators, TheTruthBatchCarriesEveryFieldOfEveryEntryThroughTheEncoding) {
  TruthBatcher b(kPlant);
  for (int64_t k = 100; k < 125; ++k) {
    const ControlAnswer answer = truth_answer(k);
    ASSERT_EQ(b.add(k, truth_sample(k), 5000.0 + 0.5 * static_cast<double>(k), k - 1,
                    k % 5 == 3 ? nullptr : &answer),
              nullptr);
  }
  hddservo::plant_truth_t* done = b.flush();
  ASSERT_NE(done, nullptr);
  done->t_mono_ns = 123456789;
  const hddservo::plant_truth_t m = through_bytes(*done);
  EXPECT_EQ(m.seq, 100);
  EXPECT_EQ(m.sender_id, kPlant);
  EXPECT_EQ(m.t_mono_ns, 123456789);
  EXPECT_EQ(m.n, 25);
  EXPECT_EQ(m.previous_seq, 99);
  for (int i = 0; i < 25; ++i) {
    const int64_t k = 100 + i;
    const plant::PlantSample s = truth_sample(k);
    const ControlAnswer a = truth_answer(k);
    const bool answered = k % 5 != 3;
    EXPECT_TRUE(same_bits(m.true_position[i], s.true_position)) << i;
    EXPECT_TRUE(same_bits(m.velocity[i], s.velocity)) << i;
    EXPECT_TRUE(same_bits(m.applied_u[i], s.applied_u)) << i;
    EXPECT_TRUE(same_bits(m.sensor_noise[i], s.sensor_noise)) << i;
    EXPECT_TRUE(same_bits(m.output_disturbance[i], s.output_disturbance)) << i;
    EXPECT_TRUE(same_bits(m.input_disturbance[i], s.input_disturbance)) << i;
    EXPECT_EQ(m.control_missed[i], s.control_missed ? 1 : 0) << i;
    EXPECT_TRUE(same_bits(m.measured_position[i], 5000.0 + 0.5 * static_cast<double>(k))) << i;
    EXPECT_EQ(m.answered[i], answered ? 1 : 0) << i;
    EXPECT_TRUE(same_bits(m.answer_u0[i], answered ? a.out.u[0] : 0.0)) << i;
    EXPECT_TRUE(same_bits(m.answer_reference[i], answered ? a.reference : 0.0)) << i;
    EXPECT_EQ(m.answer_mode[i], answered ? static_cast<int>(a.out.mode) : 0) << i;
    EXPECT_EQ(m.answer_saturated[i], answered && a.out.saturated ? 1 : 0) << i;
  }
}

// Lean on the hot path: a control carries only the predictions the law made, n_ahead x n_u doubles
// after the 86-byte fixed part (LCM encoding: 8-byte fingerprint + the fields), not a fixed 8 x 4
// block.
TEST(Translators, AControlCarriesOnlyThePredictionsTheLawMade) {
  ControlAnswer in;
  in.seq = 3;
  in.sender_id = kController;
  in.out.n_u = 2;
  in.out.u[0] = 0.5;
  in.out.u[1] = 0.25;
  hddservo::control_t m{};
  reserve_arrays(m);
  to_message(in, m);
  EXPECT_EQ(m.getEncodedSize(), kControlFixedBytes);  // no prediction: nothing but the fixed fields
  in.out.n_ahead = 3;
  for (int h = 0; h < 3; ++h)
    for (int i = 0; i < 2; ++i) in.out.u_ahead[h][i] = 10.0 * h + i + 0.5;
  to_message(in, m);
  EXPECT_EQ(m.getEncodedSize(), kControlFixedBytes + 8 * 3 * 2);
  EXPECT_EQ(m.n_ahead_values, 6);
  EXPECT_EQ(m.u_ahead[2 * 2 + 1], 21.5);  // u_ahead[h n_u + i], h = 2, i = 1
  ControlAnswer out;
  from_message(through_bytes(m), out);
  EXPECT_EQ(out.out.n_ahead, 3);
  EXPECT_EQ(out.out.u_ahead[2][1], 21.5);
  EXPECT_EQ(out.out.u_ahead[3][0], 0.0);
}

// The bytes of a received control are checked before LCM decodes them: a declared prediction count
// over the protocol's 32 (which would make the decoder allocate) or a length that disagrees with it
// is refused.
TEST(Translators, AControlWhoseDeclaredSizesExceedTheProtocolIsRefusedBeforeDecoding) {
  hddservo::control_t m{};
  m.n_u = 4;
  m.n_ahead = 8;
  m.n_ahead_values = 32;
  m.u_ahead.assign(32, 1.0);
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  EXPECT_TRUE(wire_sizes_ok<hddservo::control_t>(buf.data(),
                                                 static_cast<int>(buf.size())));  // 32: the limit
  EXPECT_FALSE(wire_sizes_ok<hddservo::control_t>(buf.data(),
                                                  static_cast<int>(buf.size()) - 8));  // truncated
  m.n_ahead_values = 33;
  m.u_ahead.assign(33, 1.0);
  buf.resize(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  EXPECT_FALSE(wire_sizes_ok<hddservo::control_t>(buf.data(),
                                                  static_cast<int>(buf.size())));  // just past it
  buf[kControlFixedBytes - 2] = 0x80;  // a negative count
  EXPECT_FALSE(wire_sizes_ok<hddservo::control_t>(buf.data(), static_cast<int>(buf.size())));
  EXPECT_FALSE(wire_sizes_ok<hddservo::control_t>(buf.data(), 10));
}

// A control's length must be exactly its fixed part plus 8 bytes per declared prediction value:
// bytes past them (trailing garbage, a second message run on) are refused as a wrong length, one
// byte or eight.
TEST(Translators, AControlWithTrailingBytesIsRefusedBeforeDecoding) {
  hddservo::control_t m{};
  m.n_u = 2;
  m.n_ahead = 3;
  m.n_ahead_values = 6;
  m.u_ahead.assign(6, 0.5);
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  ASSERT_EQ(static_cast<int>(buf.size()), kControlFixedBytes + 8 * 6);
  EXPECT_TRUE(wire_sizes_ok<hddservo::control_t>(buf.data(), static_cast<int>(buf.size())));
  for (const int extra : {1, 8}) {
    std::vector<uint8_t> longer = buf;
    longer.resize(buf.size() + static_cast<size_t>(extra), 0xA5);
    EXPECT_FALSE(wire_sizes_ok<hddservo::control_t>(longer.data(), static_cast<int>(longer.size())))
        << extra;
  }
}

// A control whose prediction count disagrees with n_ahead x n_u reaches the plant node as a size it
// refuses.
TEST(Translators, APredictionCountThatDisagreesWithNAheadTimesNuIsRefusedByThePlant) {
  hddservo::control_t m{};
  m.sender_id = kController;
  m.n_u = 2;
  m.n_ahead = 2;
  m.n_ahead_values = 3;  // should be 4
  m.u_ahead.assign(3, 0.0);
  ControlAnswer out;
  from_message(through_bytes(m), out);
  EXPECT_EQ(out.out.n_ahead, -1);
  PlantAtSampleZero plant;
  plant::PlantNode& node = plant.node;
  EXPECT_EQ(node.on_control(out), plant::ControlVerdict::bad_size);
  // One value too many disagrees as much as one too few; exactly n_ahead x n_u is taken.
  m.n_ahead_values = 5;
  m.u_ahead.assign(5, 0.0);
  ControlAnswer more;
  from_message(through_bytes(m), more);
  EXPECT_EQ(more.out.n_ahead, -1);
  EXPECT_EQ(node.on_control(more), plant::ControlVerdict::bad_size);
  m.n_ahead_values = 4;
  m.u_ahead.assign(4, 0.25);
  ControlAnswer exact;
  from_message(through_bytes(m), exact);
  EXPECT_EQ(exact.out.n_ahead, 2);
  EXPECT_EQ(exact.out.u_ahead[1][1], 0.25);
}

// LCM 1.3.1's decoder leaves an array alone when its count is 0, so a control with no predictions
// decoded into the message that held one with 8 kept those 8: its sizes disagreed, and the plant
// counted a far-future control with no predictions as bad_size instead of future. A subscription
// decodes into a reused message (no allocation in the loop); decode_checked clears its arrays
// first, so the second control reads exactly as it does decoded alone.
TEST(Translators, AControlDecodedIntoAReusedMessageDependsOnThatControlAlone) {
  ControlAnswer ahead;
  ahead.seq = 5;
  ahead.sender_id = kController;
  ahead.out.n_u = 1;
  ahead.out.n_ahead = 8;
  for (int h = 0; h < 8; ++h) ahead.out.u_ahead[h][0] = 0.1 * (h + 1);
  ControlAnswer far = ahead;
  far.seq = 5 + 1'000'000'000;
  far.out.n_ahead = 0;
  auto bytes = [](const ControlAnswer& a) {
    hddservo::control_t m{};
    to_message(a, m);
    std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
  };
  const std::vector<uint8_t> first = bytes(ahead), second = bytes(far);
  hddservo::control_t reused{};
  reserve_arrays(reused);
  ASSERT_TRUE(decode_checked(reused, first.data(), static_cast<int>(first.size())));
  ASSERT_TRUE(decode_checked(reused, second.data(), static_cast<int>(second.size())));
  EXPECT_TRUE(reused.u_ahead.empty());
  ControlAnswer out;
  from_message(reused, out);
  EXPECT_EQ(out.out.n_ahead, 0) << "-1 is the size the plant refuses as bad_size";
  EXPECT_EQ(out.seq, far.seq);
  // The same through a hot subscription, as the plant receives it.
  struct OneShot final : LoopTransport {
    TransportKind kind() const noexcept override { return TransportKind::shm; }
    using LoopTransport::subscribe;
    void subscribe(HotChannel, RawHandler h, Wake) override { handler = std::move(h); }
    void advertise(HotChannel) override {}
    bool wait_for_subscribers(double) override { return true; }
    bool wait_for_subscriptions(double) override { return true; }
    bool publish_bytes(HotChannel, const uint8_t*, int) noexcept override { return false; }
    int dispatch(int64_t) noexcept override { return 0; }
    RawHandler handler;
  } transport;
  std::atomic<int64_t> wrong_type{0};
  std::vector<int> n_ahead_seen;
  HotSubscription<hddservo::control_t, ControlAnswer> sub(
      transport, HotChannel::control, wrong_type,
      [&](const ControlAnswer& a) { n_ahead_seen.push_back(a.out.n_ahead); });
  transport.handler(first.data(), static_cast<int>(first.size()));
  transport.handler(second.data(), static_cast<int>(second.size()));
  EXPECT_EQ(n_ahead_seen, (std::vector<int>{8, 0}));
  EXPECT_EQ(wrong_type.load(), 0);
}

}  // namespace
}  // namespace hddservo::transport
