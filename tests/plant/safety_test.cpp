// Drive safety in the plant (plant/safety.hpp): the watchdog that latches RETRACT, the retract's
// back-EMF velocity loop to the ramp, the crash stops, and the plant YAML keys. The plant is a
// double integrator y'' = K u without disturbances (K = kv ky), so every expectation is an exact
// recurrence computed here independently: position p_{k+1} = p_k + v_k T + K u T^2 / 2, velocity
// v_{k+1} = v_k + K u T.
#include <gtest/gtest.h>

#include <limits>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "plant/disturbance.hpp"
#include "plant/plant_node.hpp"
#include "plant/safety.hpp"

namespace hddservo::plant {
namespace {

constexpr double kT = 2.0e-4, kK = 951.2 * 3.937e6;  // [s], [track/s^2 per A]
const std::string kPlant =
    "{model: double_integrator, sample_time_s: 2.0e-4, kv: 951.2, ky: 3.937e6, input_limit: 0.5, "
    "last_track: 100000";

PlantEmulator make(const std::string& safety_keys) {
  const Config c = Config::parse(kPlant + (safety_keys.empty() ? "" : ", " + safety_keys) + "}",
                                 "safety_plant.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  const SafetyConfig safety = read_safety_config(c, info);
  return PlantEmulator(std::move(model), make_disturbances(std::nullopt, info, 1), safety);
}

ControlAnswer control(int64_t seq, double u, std::initializer_list<double> ahead = {}) {
  ControlAnswer a;
  a.seq = seq;
  a.sender_id = kController;
  a.out.n_u = 1;
  a.out.u[0] = u;
  for (double v : ahead) a.out.u_ahead[a.out.n_ahead++][0] = v;
  return a;
}

TEST(SafetyConfig, DefaultsFollowTheStrokeAndTheAmplifier) {
  const Config c = Config::parse(kPlant + "}", "safety_plant.yaml");
  const SafetyConfig s = read_safety_config(c, make_plant_model(c)->info());
  EXPECT_DOUBLE_EQ(s.watchdog_timeout_s, 0.5e-3);
  EXPECT_EQ(s.watchdog_samples, 3);  // ceil(0.5 ms / 0.2 ms)
  EXPECT_DOUBLE_EQ(s.inner_crash_stop, -1000.0);
  EXPECT_DOUBLE_EQ(s.outer_crash_stop, 101000.0);
  EXPECT_DOUBLE_EQ(s.park_position, 100500.0);
  EXPECT_DOUBLE_EQ(s.retract_velocity, 5.0e5);
  EXPECT_DOUBLE_EQ(s.retract_input_limit, 0.125);
  EXPECT_DOUBLE_EQ(s.crash_stop_restitution, 0.3);
}

TEST(SafetyConfig, BadKeysNameTheFileTheKeyAndTheExpectation) {
  auto error_of = [](const std::string& keys) -> std::string {
    try {
      const Config c = Config::parse(kPlant + ", " + keys + "}", "safety_plant.yaml");
      read_safety_config(c, make_plant_model(c)->info());
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  for (const std::string keys :
       {"watchdog_timeout_s: -1", "park_position: 500", "inner_crash_stop: 10",
        "crash_stop_restitution: 1.5", "retract_input_limit: 0.9", "retract_velocity: 0"}) {
    const std::string e = error_of(keys);
    const std::string key = keys.substr(0, keys.find(':'));
    EXPECT_NE(e.find("safety_plant.yaml"), std::string::npos) << keys << ": " << e;
    EXPECT_NE(e.find(key), std::string::npos) << keys << ": " << e;
    EXPECT_NE(e.find("expected"), std::string::npos) << keys << ": " << e;
  }
  // A misspelt safety key is refused by the model builder like any other.
  EXPECT_THROW(
      make_plant_model(Config::parse(kPlant + ", watchdog_timout_s: 1e-3}", "safety_plant.yaml")),
      ConfigError);
}

TEST(Watchdog, LatchesRetractAfterTheConfiguredHeldPeriodsPastTheControlAheadHorizon) {
  PlantEmulator emulator = make("watchdog_timeout_s: 6.0e-4");  // 3 periods
  PlantNode node(emulator, {.samples = 1000, .initial_position = 1000.0, .watchdog_samples = 3});
  node.on_tick(0);
  node.on_control(control(0, 0.01, {0.02, 0.03}));  // two predictions: periods 2 and 3 are covered
  node.on_tick(1);
  for (int64_t k = 2; k <= 6; ++k) {  // 2, 3: predictions; 4, 5, 6: held (three periods)
    const PlantSample* s = node.on_tick(k);
    EXPECT_FALSE(node.retracting()) << k;
    EXPECT_FALSE(s->retracting) << k;
  }
  const PlantSample* s = node.on_tick(7);
  EXPECT_TRUE(node.retracting());
  EXPECT_TRUE(s->retracting);
  const SafetyCounts& c = node.safety();
  EXPECT_EQ(c.retracts, 1);
  EXPECT_EQ(c.cause, RetractCause::watchdog);
  EXPECT_EQ(c.latched_seq, 7);
  EXPECT_EQ(c.last_good_seq, 3);
  // Independent: inputs 0.01 (period 1), 0.02, 0.03 (2, 3), then 0.03 held for 4, 5, 6.
  double p = 1000.0, v = 0.0, p_good = 0.0;
  const double u[] = {0.01, 0.02, 0.03, 0.03, 0.03, 0.03};
  for (int i = 0; i < 6; ++i) {
    p += v * kT + kK * u[i] * kT * kT / 2.0;
    v += kK * u[i] * kT;
    if (i == 2) p_good = p;
  }
  EXPECT_NEAR(c.position_at_last_good, p_good, 1e-9 * p_good);
  EXPECT_NEAR(c.position_at_latch, p, 1e-9 * p);
  EXPECT_NEAR(c.moved_before_latch(), p - p_good, 1e-6);
  EXPECT_EQ(node.counts().held, 3);
}

TEST(Watchdog, IgnoresControlsUntilAnExplicitReset) {
  PlantEmulator emulator = make("");
  PlantNode node(emulator, {.samples = 1000, .initial_position = 1000.0, .watchdog_samples = 3});
  node.on_tick(0);
  for (int64_t k = 1; k <= 10; ++k) node.on_tick(k);  // no control yet: the watchdog is not armed
  EXPECT_FALSE(node.retracting());
  EXPECT_EQ(node.on_control(control(10, 0.0)), ControlVerdict::accepted);
  for (int64_t k = 11; k <= 14; ++k) node.on_tick(k);  // 11: the answer; 12, 13, 14 held; ...
  EXPECT_FALSE(node.retracting());
  node.on_tick(15);  // ... 15 retracts
  ASSERT_TRUE(node.retracting());
  EXPECT_EQ(node.safety().latched_seq, 15);
  EXPECT_EQ(node.on_control(control(15, 0.2)), ControlVerdict::retracting);
  // Malformed and misordered controls keep their own causes while latched (servo stress --fault
  // counts them one for one whether or not a stall latched a retract meanwhile).
  EXPECT_EQ(node.on_control(control(15, 0.2)), ControlVerdict::duplicate);
  EXPECT_EQ(node.on_control(control(14, 0.2)), ControlVerdict::out_of_order);
  EXPECT_EQ(node.on_control(control(15, std::numeric_limits<double>::quiet_NaN())),
            ControlVerdict::not_finite);
  node.on_tick(16);
  EXPECT_TRUE(node.retracting());
  EXPECT_EQ(node.safety().ignored_controls, 1);
  EXPECT_EQ(node.counts().duplicates + node.counts().out_of_order + node.counts().not_finite, 3);
  EXPECT_EQ(node.counts().accepted, 1);
  EXPECT_TRUE(node.reset_retract());
  EXPECT_FALSE(node.reset_retract());  // nothing latched any more
  EXPECT_EQ(node.on_control(control(16, 0.2)), ControlVerdict::accepted);
  const PlantSample* s = node.on_tick(17);
  EXPECT_FALSE(s->retracting);
  EXPECT_DOUBLE_EQ(s->applied_u, 0.2);
}

TEST(Watchdog, NeverFiresWhileEveryControlArrives) {
  PlantEmulator emulator = make("");
  PlantNode node(emulator, {.samples = 5000, .initial_position = 1000.0, .watchdog_samples = 1});
  for (int64_t k = 0; k < 5000; ++k) {
    node.on_tick(k);
    node.on_control(control(k, k % 2 == 0 ? 1e-4 : -1e-4));
  }
  EXPECT_EQ(node.safety().retracts, 0);
  EXPECT_EQ(node.counts().deadline_misses, 0);
}

TEST(Retract, BackEmfVelocityLoopDrivesTheHeadToTheRampWithinTheCurrentLimitAndParks) {
  PlantEmulator emulator = make("crash_stop_restitution: 0.5");
  EXPECT_NEAR(emulator.retract_gain(), 2.0 / (4.0 * kK * kT),
              1e-9 * emulator.retract_gain());  // K_r = 1 / (2 K T)
  EXPECT_DOUBLE_EQ(emulator.retract_input_limit(), 0.125);
  PlantNode node(emulator, {.samples = 100000, .initial_position = 50000.0, .watchdog_samples = 2});
  node.on_tick(0);
  node.on_control(
      control(0, -0.5));  // full current towards the inner stop, then the controller dies
  // Independent recurrence of the same periods: -0.5 A for periods 1..3 (answer, then 2 held), then
  // u = clamp(K_r (v_r - v), +-0.125) until p >= 100500, where the ramp holds the head at rest.
  const double Kr = 1.0 / (2.0 * kK * kT), vr = 5.0e5, ur = 0.125, park = 100500.0;
  double p = 50000.0, v = 0.0;
  int64_t parked_at = -1;
  for (int64_t k = 1; k < 100000 && parked_at < 0; ++k) {
    const PlantSample* s = node.on_tick(k);
    const bool retract = k >= 4;
    ASSERT_EQ(s->retracting, retract) << k;
    const double u = retract ? std::clamp(Kr * (vr - v), -ur, ur) : -0.5;
    p += v * kT + kK * u * kT * kT / 2.0;
    v += kK * u * kT;
    if (retract && p >= park) {
      parked_at = k;
      p = park;
      v = 0.0;
    }
    ASSERT_NEAR(s->applied_u, u, 1e-12) << k;
    ASSERT_LE(std::abs(s->applied_u), retract ? ur : 0.5) << k;
    ASSERT_NEAR(s->true_position, p, 1e-7 * std::abs(p)) << k;
    ASSERT_LE(s->velocity, vr * (1.0 + 1e-9)) << k;  // the loop approaches v_r from below
  }
  ASSERT_GT(parked_at, 0);
  EXPECT_EQ(node.safety().parked_seq, parked_at);
  EXPECT_EQ(node.safety().latched_seq, 4);
  // Parked: held at the ramp, at rest, whatever follows.
  for (int64_t k = parked_at + 1; k < parked_at + 50; ++k) {
    const PlantSample* s = node.on_tick(k);
    EXPECT_DOUBLE_EQ(s->true_position, park);
    EXPECT_DOUBLE_EQ(s->velocity, 0.0);
    EXPECT_TRUE(s->parked);
  }
  // About 50,500 tracks at 5e5 track/s plus the stop of the -0.5 A swing: a tenth of a second or
  // so.
  EXPECT_GT((parked_at - 4) * kT, 0.1);
  EXPECT_LT((parked_at - 4) * kT, 0.2);
}

TEST(CrashStops, TheHeadBouncesOffTheInnerStopWithTheStatedRestitutionAndNeverLeavesTheStroke) {
  PlantEmulator emulator = make("crash_stop_restitution: 0.5");
  emulator.start(0.0);
  ControlOutput push;
  push.u[0] = -0.5;
  double p = 0.0, v = 0.0;
  int64_t first_hit = -1;
  for (int k = 1; k <= 20000; ++k) {
    const PlantSample& s = emulator.step(&push);
    ASSERT_GE(s.true_position, -1000.0) << k;
    if (first_hit < 0) {
      p += v * kT - kK * 0.5 * kT * kT / 2.0;
      v -= kK * 0.5 * kT;
      if (p < -1000.0) {
        first_hit = k;
        EXPECT_TRUE(s.at_crash_stop);
        EXPECT_DOUBLE_EQ(s.true_position, -1000.0);
        EXPECT_NEAR(s.velocity, -0.5 * v, 1e-9 * std::abs(v));
      } else {
        ASSERT_NEAR(s.true_position, p, 1e-9 * std::max(1.0, std::abs(p))) << k;
        ASSERT_FALSE(s.at_crash_stop) << k;
      }
    }
  }
  // sqrt(2 * 1000 / (K * 0.5)) = 1.03 ms: the sixth period.
  EXPECT_EQ(first_hit, 6);
  // Under a constant push (a T per period) each impact returns at the speed it left: impacts at
  // about 6 a T, 3 a T, 1.5 a T; the third rebound (0.75 a T) is slower than one period's push, so
  // the head rests on the stop from then on: three hits, then one resting contact.
  EXPECT_EQ(emulator.crash_stop_hits(), 3);
  EXPECT_DOUBLE_EQ(emulator.last().true_position, -1000.0);
  EXPECT_DOUBLE_EQ(emulator.last().velocity, 0.0);
}

TEST(CrashStops, TheOuterStopBoundsAHeldFullCurrentAndAStrikeKeepsTheCoilCurrent) {
  // A voltage-driven VCM with back-EMF and inductance (three states): the strike resets position
  // and velocity only.
  const Config c = Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  PlantModel* raw = model.get();
  PlantEmulator emulator(std::move(model), make_disturbances(std::nullopt, info, 1),
                         read_safety_config(c, info));
  emulator.start(99000.0);
  ControlOutput push;
  push.u[0] = 12.0;
  for (int k = 0; k < 20; ++k) emulator.step(&push);
  const double i_before = raw->current(), v_before = raw->velocity();
  ASSERT_GT(i_before, 0.0);
  ASSERT_GT(v_before, 0.0);
  raw->strike(99500.0, 0.3);
  EXPECT_NEAR(raw->position(), 99500.0, 1e-9);
  EXPECT_NEAR(raw->velocity(), -0.3 * v_before, 1e-9 * v_before);
  EXPECT_NEAR(raw->current(), i_before, 1e-12);
  double max_position = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const PlantSample& s = emulator.step(&push);
    max_position = std::max(max_position, s.true_position);
    if (s.at_crash_stop) {
      EXPECT_DOUBLE_EQ(s.true_position, 101000.0);
    }
  }
  EXPECT_LE(max_position, 101000.0);
  EXPECT_GE(emulator.crash_stop_hits(), 1);
}

std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The message read_safety_config throws for `keys`, or "" when it accepts them.
std::string config_error(const std::string& keys) {
  try {
    const Config c = Config::parse(kPlant + ", " + keys + "}", "safety_plant.yaml");
    read_safety_config(c, make_plant_model(c)->info());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Each key's limit itself (accepted or refused as its range says), the closest double inside and
// the closest outside. Stroke 100000 tracks, input_limit 0.5 A.
TEST(SafetyConfig, EveryKeysLimitIsJudgedOnTheLimitAndOneUlpEitherSide) {
  const double up = std::numeric_limits<double>::infinity(), down = -up;
  struct Case {
    std::string key;
    double value;
    bool accepted;
  };
  const std::vector<Case> cases{
      {"watchdog_timeout_s", 0.0, true},  // 0: off
      {"watchdog_timeout_s", std::nextafter(0.0, down), false},
      {"watchdog_timeout_s", 10e-3, true},
      {"watchdog_timeout_s", std::nextafter(10e-3, up), false},
      {"inner_crash_stop", 0.0, false},  // must lie below track 0
      {"inner_crash_stop", std::nextafter(0.0, down), true},
      {"outer_crash_stop", 100000.0,
       false},  // must lie beyond last_track (park_position given inside)
      {"crash_stop_restitution", 0.0, true},
      {"crash_stop_restitution", std::nextafter(0.0, down), false},
      {"crash_stop_restitution", 1.0, true},
      {"crash_stop_restitution", std::nextafter(1.0, up), false},
      {"park_position", 101000.0, true},  // on the outer stop: allowed
      {"park_position", std::nextafter(101000.0, up), false},
      {"park_position", 100000.0, false},  // on the last track: not past the data band
      {"park_position", std::nextafter(100000.0, up), true},
      {"retract_velocity", 0.0, false},
      {"retract_velocity", std::nextafter(0.0, up), true},
      {"retract_input_limit", 0.5, true},  // the amplifier's limit itself
      {"retract_input_limit", std::nextafter(0.5, up), false},
      {"retract_input_limit", 0.0, false},
      {"retract_input_limit", std::nextafter(0.0, up), true},
  };
  for (const Case& c : cases) {
    const std::string e = config_error(c.key + ": " + exact(c.value));
    EXPECT_EQ(e.empty(), c.accepted) << c.key << " = " << exact(c.value) << ": " << e;
    if (!c.accepted) {
      EXPECT_NE(e.find(c.key), std::string::npos) << e;
    }
  }
  // The outer stop one ulp past the stroke is accepted (with the ramp between them).
  EXPECT_EQ(config_error("outer_crash_stop: " + exact(std::nextafter(100000.0, up)) +
                         ", park_position: " + exact(std::nextafter(100000.0, up))),
            "");
}

// Configured values come back as given (none at its default), and the watchdog's periods are
// ceil(timeout / T): a timeout of exactly n periods is n, one a hair longer n + 1, one shorter than
// a period still 1.
TEST(SafetyConfig, ConfiguredValuesAreReadBackAndTheWatchdogRoundsUpToWholePeriods) {
  const Config c = Config::parse(
      kPlant +
          ", watchdog_timeout_s: 1.0e-3, inner_crash_stop: -250, outer_crash_stop: 100700,"
          " crash_stop_restitution: 0.42, park_position: 100321, retract_velocity: 2.5e5,"
          " retract_input_limit: 0.07}",
      "safety_plant.yaml");
  const SafetyConfig s = read_safety_config(c, make_plant_model(c)->info());
  EXPECT_EQ(s.watchdog_timeout_s, 1.0e-3);
  EXPECT_EQ(s.watchdog_samples, 5);
  EXPECT_EQ(s.inner_crash_stop, -250.0);
  EXPECT_EQ(s.outer_crash_stop, 100700.0);
  EXPECT_EQ(s.crash_stop_restitution, 0.42);
  EXPECT_EQ(s.park_position, 100321.0);
  EXPECT_EQ(s.retract_velocity, 2.5e5);
  EXPECT_EQ(s.retract_input_limit, 0.07);
  auto periods = [](double timeout) {
    const Config c = Config::parse(kPlant + ", watchdog_timeout_s: " + exact(timeout) + "}",
                                   "safety_plant.yaml");
    return read_safety_config(c, make_plant_model(c)->info()).watchdog_samples;
  };
  EXPECT_EQ(periods(3 * kT), 3);
  EXPECT_EQ(periods(3 * kT * (1.0 + 1e-6)), 4);
  EXPECT_EQ(periods(3 * kT * (1.0 - 1e-6)), 3);
  EXPECT_EQ(periods(0.1 * kT), 1);
  EXPECT_EQ(periods(0.0), 0);
  // The emulator and the plant's safety report carry the configured values, not the defaults.
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  PlantEmulator emulator(std::move(model), make_disturbances(std::nullopt, info, 1), s);
  EXPECT_EQ(emulator.retract_input_limit(), 0.07);
  PlantNode node(emulator,
                 {.samples = 10, .initial_position = 0.0, .watchdog_samples = s.watchdog_samples});
  const nlohmann::json r = nlohmann::json::parse(safety_report_json(node, emulator));
  EXPECT_EQ(r["watchdog_samples"], 5);
  EXPECT_NEAR(r["watchdog_timeout_s"].get<double>(), 1.0e-3, 1e-15);
  EXPECT_EQ(r["inner_crash_stop"].get<double>(), -250.0);
  EXPECT_EQ(r["outer_crash_stop"].get<double>(), 100700.0);
  EXPECT_EQ(r["crash_stop_restitution"].get<double>(), 0.42);
  EXPECT_EQ(r["park_position"].get<double>(), 100321.0);
  EXPECT_EQ(r["retract_velocity"].get<double>(), 2.5e5);
  EXPECT_EQ(r["retract_input_limit"].get<double>(), 0.07);
  EXPECT_NEAR(r["retract_gain"].get<double>(), 1.0 / (2.0 * kK * kT), 1e-9 / (kK * kT));
}

// One held period fewer than the watchdog allows never latches; a control that then arrives
// restarts the count; watchdog_samples held periods after it, the next uncovered period latches.
TEST(Watchdog, OneHeldPeriodUnderTheLimitNeverLatchesAndAControlRestartsTheCount) {
  for (const int64_t n : {1, 3, 5}) {
    PlantEmulator emulator = make("");
    PlantNode node(emulator, {.samples = 1000, .initial_position = 1000.0, .watchdog_samples = n});
    node.on_tick(0);
    node.on_control(control(0, 0.0));
    node.on_tick(1);                                   // the answer
    for (int64_t k = 2; k <= n; ++k) node.on_tick(k);  // n - 1 held
    EXPECT_FALSE(node.retracting()) << n;
    node.on_control(control(n, 0.0));  // in time for n + 1
    const int64_t answered = n + 1;
    node.on_tick(answered);
    for (int64_t k = answered + 1; k <= answered + n; ++k) {  // n held
      node.on_tick(k);
      ASSERT_FALSE(node.retracting()) << n << " " << k;
    }
    node.on_tick(answered + n + 1);
    EXPECT_TRUE(node.retracting()) << n;
    EXPECT_EQ(node.safety().latched_seq, answered + n + 1) << n;
    EXPECT_EQ(node.safety().last_good_seq, answered) << n;
    EXPECT_EQ(node.counts().held, (n - 1) + n) << n;
  }
}

// Retract from the other side of the ramp: a head between the ramp and the outer stop is driven
// back down to it, u = clamp(K_r (-v_r - v), +-u_r), and parks when it reaches it from above.
TEST(Retract, AHeadPastTheRampIsDrivenBackDownToItAndParks) {
  PlantEmulator emulator = make("");
  PlantNode node(emulator,
                 {.samples = 100000, .initial_position = 100900.0, .watchdog_samples = 2});
  node.on_tick(0);
  node.on_control(control(0, 0.0));
  const double Kr = 1.0 / (2.0 * kK * kT), vr = 5.0e5, ur = 0.125, park = 100500.0;
  double p = 100900.0, v = 0.0;
  int64_t parked_at = -1;
  for (int64_t k = 1; k < 1000 && parked_at < 0; ++k) {
    const PlantSample* s = node.on_tick(k);
    const bool retract = k >= 4;  // answer at 1, held 2, 3, latched at 4
    ASSERT_EQ(s->retracting, retract) << k;
    const double u = retract ? std::clamp(Kr * (-vr - v), -ur, ur) : 0.0;
    p += v * kT + kK * u * kT * kT / 2.0;
    v += kK * u * kT;
    if (retract && p <= park) {
      parked_at = k;
      p = park;
      v = 0.0;
    }
    ASSERT_NEAR(s->applied_u, u, 1e-12) << k;
    ASSERT_NEAR(s->true_position, p, 1e-9 * p) << k;
    ASSERT_LE(s->true_position, 101000.0) << k;
    ASSERT_GE(s->velocity, -vr * (1.0 + 1e-9)) << k;
  }
  ASSERT_GT(parked_at, 4);
  EXPECT_EQ(node.safety().parked_seq, parked_at);
  // The report: retract periods 4 .. parked_at, i.e. parked_at - 4 + 1 periods of T from latch to
  // ramp.
  const nlohmann::json report = nlohmann::json::parse(safety_report_json(node, emulator));
  EXPECT_EQ(report["latched_seq"], 4);
  EXPECT_EQ(report["parked_seq"], parked_at);
  EXPECT_TRUE(report["parked"].get<bool>());
  EXPECT_NEAR(report["time_to_park_s"].get<double>(), static_cast<double>(parked_at - 4 + 1) * kT,
              1e-15);
  EXPECT_EQ(node.on_tick(parked_at + 1)->applied_u, 0.0) << "parked: no input";
  EXPECT_DOUBLE_EQ(node.on_tick(parked_at + 2)->true_position, park);
  EXPECT_EQ(emulator.crash_stop_hits(), 0);
}

// A head exactly on a crash stop is not a hit (the stops are the ends of [inner, outer]); the
// smallest push past it is one, at either end.
TEST(CrashStops, AHeadOnEitherStopIsNoHitAndThePushPastItIs) {
  for (const double stop : {-1000.0, 101000.0}) {
    PlantEmulator emulator = make("");
    emulator.start(stop);
    ControlOutput none;
    for (int k = 0; k < 10; ++k) {
      const PlantSample& s = emulator.step(&none);
      ASSERT_FALSE(s.at_crash_stop) << stop;
      ASSERT_EQ(s.true_position, stop);
    }
    EXPECT_EQ(emulator.crash_stop_hits(), 0) << stop;
    ControlOutput push;
    push.u[0] = stop < 0.0 ? -1e-6 : 1e-6;
    const PlantSample& s = emulator.step(&push);
    EXPECT_TRUE(s.at_crash_stop) << stop;
    EXPECT_EQ(s.true_position, stop);
    EXPECT_EQ(emulator.crash_stop_hits(), 1) << stop;
  }
}

// Both stops, mirrored, against an independent recurrence of the documented rule
// (plant/safety.hpp): a push of a = K 0.5 A towards the stop from 1000 tracks short of it,
// restitution 0.45 (chosen so that no return to the stop falls exactly on a sample instant).
// Impacts: 6 a T (k = 6), rebound 2.7 a T, back after 6 periods at 3.3 a T (k = 12), rebound 1.485
// a T, back after 3 at 1.515 a T (k = 15), whose rebound 0.68 a T is slower than one period's push
// a T: at rest from then on. Three hits at either end.
TEST(CrashStops, EitherStopTurnsTheHeadBackWithTheStatedRestitutionAtTheSameSamples) {
  constexpr double e = 0.45;
  for (const double direction : {-1.0, 1.0}) {
    const double stop = direction < 0.0 ? -1000.0 : 101000.0, from = stop - direction * 1000.0;
    PlantEmulator emulator = make("crash_stop_restitution: 0.45");
    emulator.start(from);
    ControlOutput push;
    push.u[0] = 0.5 * direction;
    const double a = kK * 0.5 * direction;
    double p = from, v = 0.0;
    bool on_stop = false;
    std::vector<int> hits;
    for (int k = 1; k <= 200; ++k) {
      const PlantSample& s = emulator.step(&push);
      if (s.at_crash_stop && !on_stop) hits.push_back(k);
      on_stop = s.at_crash_stop;
      const double v_before = v;
      p += v * kT + a * kT * kT / 2.0;
      v += a * kT;
      if (direction * (p - stop) > 0.0) {
        if (!(direction * (s.true_position - stop) <= 0.0))
          ADD_FAILURE() << "past the stop at " << k;
        const double dv = v - v_before;
        const bool resting = e * std::abs(v) <= std::abs(dv);
        p = stop;
        v = resting ? 0.0 : -e * v;
      }
      ASSERT_NEAR(s.true_position, p, 1e-9 * std::abs(p)) << direction << " " << k;
      ASSERT_NEAR(s.velocity, v, 1e-9 * kK * kT) << direction << " " << k;
    }
    EXPECT_EQ(hits, (std::vector<int>{6, 12, 15})) << direction;
    EXPECT_EQ(emulator.crash_stop_hits(), 3) << direction;
    EXPECT_EQ(emulator.last().true_position, stop);
    EXPECT_EQ(emulator.last().velocity, 0.0);
  }
}

// A reset releases the latch and restarts the watchdog's count: with no control after it, the plant
// holds watchdog_samples periods again before it latches anew (not at the first uncovered period).
TEST(Watchdog, AResetRestartsTheHeldPeriodCount) {
  PlantEmulator emulator = make("");
  PlantNode node(emulator, {.samples = 1000, .initial_position = 1000.0, .watchdog_samples = 3});
  node.on_tick(0);
  node.on_control(control(0, 0.0));
  for (int64_t k = 1; k <= 5; ++k) node.on_tick(k);  // 1: the answer; 2, 3, 4 held; 5 latches
  ASSERT_TRUE(node.retracting());
  ASSERT_EQ(node.safety().latched_seq, 5);
  ASSERT_TRUE(node.reset_retract());
  for (int64_t k = 6; k <= 8; ++k) {
    node.on_tick(k);
    EXPECT_FALSE(node.retracting()) << k;
  }
  node.on_tick(9);
  EXPECT_TRUE(node.retracting());
  EXPECT_EQ(node.safety().latched_seq, 9);
  EXPECT_EQ(node.safety().retracts, 2);
}

}  // namespace
}  // namespace hddservo::plant
