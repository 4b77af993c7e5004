// The plant emulator's input policy on a missed control: the last control's control-ahead prediction,
// once, else the last applied input held (plant/emulator.hpp).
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

controller::ControlOutput control(double u, bool with_next, double u_next) {
  controller::ControlOutput out;
  out.n_u = 1;
  out.u[0] = u;
  out.has_next = with_next;
  out.u_next[0] = u_next;
  return out;
}

TEST(PlantEmulator, AMissAppliesTheLastPredictionOnceThenHoldsIt) {
  PlantEmulator e = make();
  e.start(0.0);
  const auto c = control(0.3, true, -0.2);
  EXPECT_DOUBLE_EQ(e.step(&c).applied_u, 0.3);
  const PlantSample& missed = e.step(nullptr);
  EXPECT_TRUE(missed.control_missed);
  EXPECT_TRUE(missed.control_predicted);
  EXPECT_DOUBLE_EQ(missed.applied_u, -0.2);
  const PlantSample& again = e.step(nullptr);  // a second miss in a row: the prediction is held, not reused as new
  EXPECT_TRUE(again.control_missed);
  EXPECT_FALSE(again.control_predicted);
  EXPECT_DOUBLE_EQ(again.applied_u, -0.2);
  EXPECT_EQ(e.misses(), 2);
  EXPECT_EQ(e.predicted_misses(), 1);
}

TEST(PlantEmulator, WithoutAPredictionAMissHoldsTheLastInput) {
  PlantEmulator e = make();
  e.start(0.0);
  const auto c = control(0.3, false, -0.2);
  e.step(&c);
  const PlantSample& missed = e.step(nullptr);
  EXPECT_TRUE(missed.control_missed);
  EXPECT_FALSE(missed.control_predicted);
  EXPECT_DOUBLE_EQ(missed.applied_u, 0.3);
  EXPECT_EQ(e.predicted_misses(), 0);
}

}  // namespace
}  // namespace hddservo::plant
