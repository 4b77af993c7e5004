// The plant emulator's input policy on missed controls: the last control's control-ahead predictions in
// order, then the last applied input held (plant/emulator.hpp).
#include "plant/emulator.hpp"

#include <gtest/gtest.h>

#include "plant/disturbance.hpp"

namespace hddservo::plant {
namespace {

PlantEmulator make() {
  const Config c = Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  return PlantEmulator(std::move(model), make_disturbances(std::nullopt, info, 1));
}

controller::ControlOutput control(double u, std::initializer_list<double> ahead) {
  controller::ControlOutput out;
  out.n_u = 1;
  out.u[0] = u;
  for (double v : ahead) out.u_ahead[out.n_ahead++][0] = v;
  return out;
}

TEST(PlantEmulator, MissesApplyTheLastControlsPredictionsInOrderThenHoldTheLast) {
  PlantEmulator e = make();
  e.start(0.0);
  const auto c = control(0.3, {-0.2, 0.1});
  EXPECT_DOUBLE_EQ(e.step(&c).applied_u, 0.3);
  for (double expected : {-0.2, 0.1}) {
    const PlantSample& s = e.step(nullptr);
    EXPECT_TRUE(s.control_missed);
    EXPECT_TRUE(s.control_predicted);
    EXPECT_DOUBLE_EQ(s.applied_u, expected);
  }
  const PlantSample& beyond = e.step(nullptr);  // past the horizon: the last input is held
  EXPECT_TRUE(beyond.control_missed);
  EXPECT_FALSE(beyond.control_predicted);
  EXPECT_DOUBLE_EQ(beyond.applied_u, 0.1);
  EXPECT_EQ(e.misses(), 3);
  EXPECT_EQ(e.predicted_misses(), 2);
  // A fresh control restarts the count: its first prediction serves the next miss.
  const auto d = control(0.5, {0.4});
  e.step(&d);
  EXPECT_DOUBLE_EQ(e.step(nullptr).applied_u, 0.4);
}

TEST(PlantEmulator, WithoutPredictionsAMissHoldsTheLastInput) {
  PlantEmulator e = make();
  e.start(0.0);
  const auto c = control(0.3, {});
  e.step(&c);
  const PlantSample& missed = e.step(nullptr);
  EXPECT_TRUE(missed.control_missed);
  EXPECT_FALSE(missed.control_predicted);
  EXPECT_DOUBLE_EQ(missed.applied_u, 0.3);
  EXPECT_EQ(e.predicted_misses(), 0);
}

}  // namespace
}  // namespace hddservo::plant
