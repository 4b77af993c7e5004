// The fault stage (transport/fault_stage.hpp) and the fault specs (transport/fault_spec.hpp): each
// fault is decided per seq from the seed alone, what leaves is the input with exactly the counted
// drops, duplicates and swaps, the rates come out as asked, and a malformed spec names itself and
// what was expected.
#include "transport/fault_stage.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "seq_recorder.hpp"

namespace hddservo::transport {
namespace {

struct StageRun {
  std::vector<int64_t> out;
  ChannelFaultCounts counts;
};

StageRun run(const ChannelFaultRates& rates, int64_t n) {
  StageRun r;
  FaultStage stage(std::make_unique<SeqRecorder>(r.out), HotChannel::control, rates);
  for (int64_t k = 0; k < n; ++k) {
    const auto m = seq_message(k);
    stage.publish_bytes(HotChannel::control, m.data(), static_cast<int>(m.size()));
  }
  r.counts = stage.counts();
  return r;
}

TEST(FaultStage, WhatLeavesIsTheInputWithExactlyTheCountedDropsDuplicatesAndSwaps) {
  const ChannelFaultRates rates{
      .drop = 0.05, .duplicate = 0.05, .reorder = 0.05, .seed = 7, .max_seq = 19'990};
  const StageRun r = run(rates, 20'000);
  // An independent replay of the rule from fault_decision alone.
  std::vector<int64_t> expected;
  int64_t drops = 0, dups = 0, swaps = 0, held = -1;
  for (int64_t k = 0; k < 20'000; ++k) {
    if (held >= 0) {
      expected.push_back(k);
      expected.push_back(held);
      held = -1;
      ++swaps;
      continue;
    }
    switch (fault_decision(rates, HotChannel::control, k)) {
      case 1:
        ++drops;
        break;
      case 2:
        expected.push_back(k), expected.push_back(k), ++dups;
        break;
      case 3:
        held = k;
        break;
      default:
        expected.push_back(k);
    }
  }
  EXPECT_EQ(r.out, expected);
  EXPECT_EQ(r.counts.dropped, drops);
  EXPECT_EQ(r.counts.duplicated, dups);
  EXPECT_EQ(r.counts.reordered, swaps);
  EXPECT_EQ(r.counts.published, static_cast<int64_t>(r.out.size()));
  EXPECT_EQ(r.counts.messages, 20'000);
  EXPECT_EQ(r.counts.published, 20'000 - drops + dups);
  // Each rate comes out as asked: binomial, sigma = sqrt(n p (1 - p)) = 31 of about 20,000 x 0.05 =
  // 1,000 (the swap partners are not drawn, so reorders count over fewer draws); 5 sigma.
  for (int64_t c : {drops, dups, swaps}) EXPECT_NEAR(static_cast<double>(c), 1000.0, 160.0);
  // Nothing past max_seq is faulted.
  for (int64_t k = 19'991; k < 20'000; ++k)
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), k), 1) << k;
}

TEST(FaultStage, TheFaultedSamplesDependOnTheSeedAloneNotOnWhichMessagesCame) {
  const ChannelFaultRates rates{.drop = 0.1, .seed = 42};
  std::vector<int64_t> a, b;
  for (int64_t k = 0; k < 5000; ++k)
    if (fault_decision(rates, HotChannel::control, k) == 1) a.push_back(k);
  // The same seqs offered in another order, with gaps, decide the same.
  for (int64_t k = 4999; k >= 0; k -= 1)
    if (k % 3 != 0 && fault_decision(rates, HotChannel::control, k) == 1) b.push_back(k);
  std::vector<int64_t> a_without;
  for (int64_t k : a)
    if (k % 3 != 0) a_without.push_back(k);
  std::reverse(b.begin(), b.end());
  EXPECT_EQ(a_without, b);
  const ChannelFaultRates other{.drop = 0.1, .seed = 43};
  int64_t same = 0;
  for (int64_t k = 0; k < 5000; ++k)
    same += (fault_decision(other, HotChannel::control, k) == 1) &&
            (fault_decision(rates, HotChannel::control, k) == 1);
  EXPECT_LT(same, 100) << "another seed faults other samples (about 5000 x 0.01 = 50 in common)";
  int64_t same_channel = 0;
  for (int64_t k = 0; k < 5000; ++k)
    same_channel += (fault_decision(rates, HotChannel::position, k) == 1) &&
                    (fault_decision(rates, HotChannel::control, k) == 1);
  // A reordered position means no control for that sample: with one draw for both channels a
  // control reorder could never fall on a sample that exists (a launch would show 64 position
  // swaps, 0 control).
  EXPECT_LT(same_channel, 100) << "another channel faults other samples";
}

// A reference_t covers seq .. last_seq: the stage counts its samples too, clipped to the run, as
// the monitor counts what it finds missing or twice by sample.
TEST(FaultStage, CountsTheSamplesOfTheReferenceRunsItFaults) {
  std::vector<int64_t> out;
  const ChannelFaultRates rates{
      .drop = 0.3, .duplicate = 0.3, .seed = 3, .max_seq = 1000, .run_samples = 1000};
  FaultStage stage(std::make_unique<SeqRecorder>(out), HotChannel::reference, rates);
  int64_t dropped = 0, duplicated = 0;
  for (int64_t seq = 0; seq < 1000;
       seq += 10) {  // runs of 10 samples, the last one reaching past the run
    std::array<uint8_t, 24> m = seq_message(seq);
    const int64_t last = seq + 9 + (seq == 990 ? 5 : 0);
    for (int i = 0; i < 8; ++i)
      m[static_cast<size_t>(23 - i)] = static_cast<uint8_t>(last >> (8 * i));
    stage.publish_bytes(HotChannel::reference, m.data(), static_cast<int>(m.size()));
    const int d = fault_decision(rates, HotChannel::reference, seq);
    if (d == 1) dropped += 10;  // clipped: 990 .. 999 is 10 samples
    if (d == 2) duplicated += 10;
  }
  EXPECT_EQ(stage.counts().dropped_samples, dropped);
  EXPECT_EQ(stage.counts().duplicated_samples, duplicated);
  EXPECT_EQ(stage.counts().dropped_samples, 10 * stage.counts().dropped);
  EXPECT_GT(stage.counts().dropped, 10);
}

TEST(FaultStage, WithoutAChannelFaultThereIsNoStage) {
  std::vector<int64_t> out;
  FaultStage* stage = nullptr;
  auto inner = std::make_unique<SeqRecorder>(out);
  LoopTransport* raw = inner.get();
  const auto t = with_channel_faults(std::move(inner),
                                     parse_faults({"nan-control:every=5", "drop:position:0.5"}),
                                     HotChannel::control, 1, 100, 103, stage);
  EXPECT_EQ(t.get(), raw);
  EXPECT_EQ(stage, nullptr);
}

// max_seq is the last seq that may be faulted: with drop = 1 every message up to and including
// max_seq is dropped and counted eligible, the one after it passes untouched and is not counted.
TEST(FaultStage, TheLastEligibleSeqIsFaultedAndTheOnePastItIsNot) {
  ChannelFaultRates rates;
  rates.drop = 1.0;
  rates.max_seq = 5;
  EXPECT_EQ(fault_decision(rates, HotChannel::control, 5), 1);
  EXPECT_EQ(fault_decision(rates, HotChannel::control, 6), 0);
  const StageRun r = run(rates, 8);
  EXPECT_EQ(r.out, (std::vector<int64_t>{6, 7}));
  EXPECT_EQ(r.counts.eligible, 6);
  EXPECT_EQ(r.counts.dropped, 6);
}

// Several seeded specs on one channel: the rates add up and the first seed given is the stage's (an
// unseeded spec before it does not count), never a later one; with none seeded, the default seed.
TEST(FaultStage, TheFirstSeedGivenOnAChannelIsTheStagesSeed) {
  auto seed_of = [](const std::vector<std::string>& specs) {
    std::vector<int64_t> out;
    FaultStage* stage = nullptr;
    const auto t = with_channel_faults(std::make_unique<SeqRecorder>(out), parse_faults(specs),
                                       HotChannel::control, 1234, 100, 103, stage);
    EXPECT_NE(stage, nullptr);
    return stage != nullptr ? stage->rates().seed : 0;
  };
  EXPECT_EQ(seed_of({"drop:control:0.1:seed=7", "dup:control:0.1:seed=99"}), 7u);
  EXPECT_EQ(seed_of({"dup:control:0.1", "drop:control:0.1:seed=7", "reorder:control:0.1:seed=99"}),
            7u);
  EXPECT_EQ(seed_of({"drop:control:0.1", "dup:control:0.1"}), 1234u);
  EXPECT_EQ(seed_of({"drop:position:0.1:seed=5", "dup:control:0.1:seed=8"}), 8u)
      << "another channel's seed is not this one's";
}

TEST(FaultSpec, ParsesEveryKindWithItsFields) {
  const auto f =
      parse_faults({"kill:controller@1.5", "stop:refgen@1.0+0.5", "drop:position:0.01:seed=9",
                    "dup:control:0.02", "reorder:reference:0.03", "nan-control:every=500",
                    "future-control:every=700", "rogue:control:count=100@0.8",
                    "stuck-sensor@1.0+0.01", "glitch@1.2:tracks=-5"});
  ASSERT_EQ(f.size(), 10u);
  EXPECT_EQ(f[0].kind, FaultKind::kill);
  EXPECT_EQ(f[0].process, "controller");
  EXPECT_DOUBLE_EQ(f[0].at_s, 1.5);
  EXPECT_EQ(f[1].kind, FaultKind::stop);
  EXPECT_DOUBLE_EQ(f[1].duration_s, 0.5);
  EXPECT_EQ(f[2].channel, HotChannel::position);
  EXPECT_EQ(f[2].process, "plant");
  EXPECT_TRUE(f[2].has_seed);
  EXPECT_EQ(f[2].seed, 9u);
  EXPECT_EQ(f[3].process, "controller");
  EXPECT_DOUBLE_EQ(f[3].rate, 0.02);
  EXPECT_EQ(f[4].process, "refgen");
  EXPECT_EQ(f[5].every, 500);
  EXPECT_EQ(f[6].kind, FaultKind::future_control);
  EXPECT_EQ(f[7].count, 100);
  EXPECT_DOUBLE_EQ(f[7].at_s, 0.8);
  EXPECT_DOUBLE_EQ(f[8].duration_s, 0.01);
  EXPECT_DOUBLE_EQ(f[9].offset, -5.0);
  EXPECT_EQ(faults_for(f, "controller"),
            (std::vector<std::string>{"dup:control:0.02", "nan-control:every=500",
                                      "future-control:every=700"}));
}

// What parse_fault says of `text`: its error's text, or "accepted".
std::string message(const std::string& text) {
  try {
    parse_fault(text);
  } catch (const FaultSpecError& e) {
    return std::string(e.what());
  }
  return std::string("accepted");
}

// The rogue's hostile kinds (tools/rogue_main.cpp): on HDD_CONTROL mixed (the default),
// negative-count or future-no-ahead; on HDD_POSITION spoof (the default) or nan. Anything else is
// refused naming what was expected.
TEST(FaultSpec, TheRoguesKindsAndChannels) {
  const auto f =
      parse_faults({"rogue:control:count=9", "rogue:control:count=9:kind=negative-count@0.7",
                    "rogue:control:count=9:kind=future-no-ahead",
                    "rogue:position:count=4:kind=nan@0.6", "rogue:position:count=4"});
  EXPECT_EQ(f[0].rogue_kind, "mixed");
  EXPECT_EQ(f[1].rogue_kind, "negative-count");
  EXPECT_DOUBLE_EQ(f[1].at_s, 0.7);
  EXPECT_EQ(f[1].count, 9);
  EXPECT_EQ(f[2].rogue_kind, "future-no-ahead");
  EXPECT_EQ(f[3].rogue_kind, "nan-position");
  EXPECT_EQ(f[3].channel, HotChannel::position);
  EXPECT_DOUBLE_EQ(f[3].at_s, 0.6);
  EXPECT_EQ(f[4].rogue_kind, "spoof-position");
  EXPECT_EQ(f[4].channel, HotChannel::position);
  EXPECT_EQ(message("rogue:control:count=9:kind=loud"),
            "--fault 'rogue:control:count=9:kind=loud': expected kind mixed, negative-count or "
            "future-no-ahead, got 'loud'");
  EXPECT_EQ(message("rogue:position:count=9:kind=mixed"),
            "--fault 'rogue:position:count=9:kind=mixed': expected kind spoof or nan on position, "
            "got 'mixed'");
  EXPECT_EQ(message("rogue:reference:count=9"),
            "--fault 'rogue:reference:count=9': expected the channel control (the plant's input) "
            "or position (the "
            "controller's), got 'reference'");
}

// The rogue publishes on control (bad controls to the plant) or position (spoofed positions to the
// controller); any other channel is refused naming both.
TEST(FaultSpec, TheRoguesChannelIsControlOrPosition) {
  EXPECT_EQ(parse_fault("rogue:position:count=50@0.6").channel, HotChannel::position);
  EXPECT_EQ(parse_fault("rogue:position:count=50@0.6").count, 50);
  EXPECT_EQ(parse_fault("rogue:control:count=5").channel, HotChannel::control);
  try {
    parse_fault("rogue:reference:count=5");
    ADD_FAILURE() << "accepted";
  } catch (const FaultSpecError& e) {
    EXPECT_NE(std::string(e.what()).find("the channel control (the plant's input) or position (the "
                                         "controller's), got 'reference'"),
              std::string::npos)
        << e.what();
  }
}

TEST(FaultSpec, AMalformedSpecNamesItselfAndWhatWasExpected) {
  EXPECT_EQ(message("kill:ctrl@1"),
            "--fault 'kill:ctrl@1': expected a process among plant, controller, refgen, monitor, "
            "bridge and relay, got 'ctrl'");
  EXPECT_EQ(message("stop:plant@1"),
            "--fault 'stop:plant@1': expected @T+D (a time and a duration in seconds), got '@1'");
  EXPECT_EQ(message("drop:control:1.5"),
            "--fault 'drop:control:1.5': expected a rate in (0, 1], got 1.5");
  EXPECT_EQ(message("drop:truth:0.1"),
            "--fault 'drop:truth:0.1': expected a channel among position, control and reference, "
            "got 'truth'");
  EXPECT_EQ(message("nan-control:every=0"),
            "--fault 'nan-control:every=0': expected a positive integer for every, got '0'");
  EXPECT_EQ(
      message("glitch@1.2:tracks=abc"),
      "--fault 'glitch@1.2:tracks=abc': expected a number of output units for tracks, got 'abc'");
  EXPECT_NE(message("explode").find("expected one of kill:PROC@T"), std::string::npos);
  EXPECT_THROW(check_faults(parse_faults({"kill:plant@3"}), 2.0, true), FaultSpecError);
  EXPECT_THROW(check_faults(parse_faults({"kill:bridge@1"}), 2.0, false), FaultSpecError);
  EXPECT_THROW(check_faults(parse_faults({"kill:relay@1"}), 2.0, false, false),
               FaultSpecError);  // no --split
  EXPECT_NO_THROW(check_faults(parse_faults({"stop:relay@1+0.2"}), 2.0, false, true));
  EXPECT_THROW(check_faults(parse_faults({"drop:control:0.6", "dup:control:0.5"}), 2.0, true),
               FaultSpecError);
  EXPECT_NO_THROW(check_faults(parse_faults({"drop:control:0.5", "dup:position:0.6"}), 2.0, true));
}

}  // namespace
}  // namespace hddservo::transport
