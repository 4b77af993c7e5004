// The plant emulator (plant/emulator.hpp): sub-samples, saturation, non-finite inputs and the input
// disturbance against an exact ZOH. Which input to apply on a miss is the plant node's rule
// (tests/plant/plant_node_test.cpp).
#include "plant/emulator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "plant/disturbance.hpp"

namespace hddservo::plant {
namespace {

PlantEmulator make() {
  const Config c =
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  return PlantEmulator(std::move(model), make_disturbances(std::nullopt, info, 1));
}

ControlOutput control(double u, std::initializer_list<double> ahead) {
  ControlOutput out;
  out.n_u = 1;
  out.u[0] = u;
  for (double v : ahead) out.u_ahead[out.n_ahead++][0] = v;
  return out;
}

// A double integrator y'' = kv ky u with three control sub-steps per sample and a 0.5 A amplifier
// limit.
constexpr double kT = 3.7879e-5, kGain = 951.2 * 3.937e6;  // [s], [track/s^2 per A]
PlantEmulator make_three_substeps() {
  const Config c = Config::parse(
      "{model: double_integrator, sample_time_s: 3.7879e-5, control_substeps: 3, "
      "input_limit: 0.5, kv: 951.2, ky: 3.937e6}",
      "three_substeps.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  return PlantEmulator(std::move(model), make_disturbances(std::nullopt, info, 1));
}

// Independent: exact ZOH over the three sub-steps h = T/3 of the inputs the plant should apply.
struct Rigid {
  double y, v;
  void advance(const double (&u)[3]) {
    const double h = kT / 3.0;
    for (double ui : u) {
      y += v * h + kGain * ui * h * h / 2.0;
      v += kGain * ui * h;
    }
  }
};

ControlOutput sub_samples(std::initializer_list<double> u) {
  ControlOutput out;
  out.n_u = 0;
  for (double v : u) out.u[out.n_u++] = v;
  return out;
}

TEST(PlantEmulator, FewerSubSamplesThanThePlantTakesRepeatTheLastOneAndSaturate) {
  PlantEmulator e = make_three_substeps();
  ASSERT_EQ(e.info().control_substeps, 3);
  Rigid ref{1234.0, 0.0};
  EXPECT_EQ(e.start(1234.0).true_position, 1234.0);
  // (sent, applied on the three sub-steps): one sub-sample; two (the last repeated); three; beyond
  // the limit in both directions (clamped at +-0.5 A); a NaN (0, the controller reports it).
  const std::vector<std::pair<ControlOutput, std::array<double, 3>>> cases = {
      {sub_samples({0.3}), {0.3, 0.3, 0.3}},
      {sub_samples({0.2, -0.1}), {0.2, -0.1, -0.1}},
      {sub_samples({-0.05, 0.1, 0.4}), {-0.05, 0.1, 0.4}},
      {sub_samples({0.9, -0.7}), {0.5, -0.5, -0.5}},
      {sub_samples({0.5000001}), {0.5, 0.5, 0.5}},
      {sub_samples({std::nan("")}), {0.0, 0.0, 0.0}},
      {sub_samples({0.1, std::numeric_limits<double>::infinity(), 0.2}), {0.1, 0.0, 0.2}},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto& [sent, applied] = cases[i];
    const PlantSample& s = e.step(&sent);
    ref.advance({applied[0], applied[1], applied[2]});
    EXPECT_NEAR(s.true_position, ref.y, 1e-12 * std::abs(ref.y)) << "case " << i;
    EXPECT_NEAR(s.velocity, ref.v, 1e-9 * std::abs(ref.v) + 1e-9) << "case " << i;
    EXPECT_NEAR(s.applied_u, (applied[0] + applied[1] + applied[2]) / 3.0, 1e-15) << "case " << i;
    EXPECT_FALSE(s.control_missed);
  }
  // A miss bridged by a one-sub-sample prediction: the prediction is repeated over the three
  // sub-steps too.
  ControlOutput with_ahead = sub_samples({0.1, 0.2});
  with_ahead.n_u = 2;
  with_ahead.n_ahead = 1;
  with_ahead.u_ahead[0][0] = -0.3;
  with_ahead.u_ahead[0][1] = 0.25;
  e.step(&with_ahead);
  ref.advance({0.1, 0.2, 0.2});
  const PlantSample& s = e.step(with_ahead.u_ahead[0], with_ahead.n_u, AppliedInput::prediction);
  ref.advance({-0.3, 0.25, 0.25});
  EXPECT_TRUE(s.control_predicted);
  EXPECT_NEAR(s.true_position, ref.y, 1e-12 * std::abs(ref.y));
  EXPECT_NEAR(s.applied_u, (-0.3 + 0.25 + 0.25) / 3.0, 1e-15);
}

// The force disturbance reaches the model: with no control, the head moves as the exact ZOH of the
// input disturbance the emulator reports (one sub-step per sample, so the reported mean is the
// applied value).
TEST(PlantEmulator, TheInputDisturbanceDrivesTheModel) {
  const Config c =
      Config::parse("{model: double_integrator, sample_time_s: 3.7879e-5, kv: 951.2, ky: 3.937e6}",
                    "one_substep.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  const Config d =
      Config::parse("disturbances: { force_noise_sigma: 1.0e-3 }", "d.yaml").at("disturbances");
  PlantEmulator e(std::move(model), make_disturbances(d, info, 5));
  e.start(500.0);
  const ControlOutput zero = sub_samples({0.0});
  double y = 500.0, v = 0.0, largest = 0.0;
  for (int k = 0; k < 200; ++k) {
    const PlantSample& s = e.step(&zero);
    const double u = s.input_disturbance;
    y += v * kT + kGain * u * kT * kT / 2.0;
    v += kGain * u * kT;
    largest = std::max(largest, std::abs(u));
    ASSERT_NEAR(s.true_position, y, 1e-12 * std::abs(y)) << k;
    EXPECT_EQ(s.applied_u, 0.0);
  }
  EXPECT_GT(largest, 1e-4);  // the disturbance was there (sigma 1e-3 A)
  EXPECT_GT(std::abs(y - 500.0), 1e-3);
}

TEST(PlantEmulator, AHeldStepAppliesTheLastInputAgain) {
  PlantEmulator e = make();
  e.start(0.0);
  const auto c = control(0.3, {});
  e.step(&c);
  const PlantSample& held = e.step(nullptr);
  EXPECT_TRUE(held.control_missed);
  EXPECT_FALSE(held.control_predicted);
  EXPECT_DOUBLE_EQ(held.applied_u, 0.3);
}

}  // namespace
}  // namespace hddservo::plant
