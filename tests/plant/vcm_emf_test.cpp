// vcm_emf: Shim & Morris eq. (1) with the constants of config/plants/vcm_emf.yaml.
#include "plant/vcm_emf_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hddservo::plant {
namespace {

const std::string kPlant = std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml";
constexpr double kTs = 60.0 / 7200.0 / 220.0;
constexpr double kKy = 1e5 / 0.0254;  // [track/m]

// The head sees the IEEJ benchmark's acceleration constant: x2' / Ts per ampere = Kt Ra ky / J
// = 951.2 m/(s^2 A) x 3.937e6 track/m (relative 1e-4: Kt is given to 4 digits).
TEST(VcmEmf, AccelerationConstantMatchesBenchmark) {
  auto m = make_plant_model(Config::load_file(kPlant));
  const auto& lin = dynamic_cast<const LinearPlantModel&>(*m);
  const double accel_track = lin.spec().continuous.A(1, 2) / kTs;  // [track/s^2 per A]
  EXPECT_NEAR(accel_track / (951.2 * kKy), 1.0, 1e-4);
  EXPECT_EQ(m->info().input_unit, "V");
  EXPECT_DOUBLE_EQ(m->info().input_limit, 12.0);
}

// Held voltage V from rest: the current rises as V/R (1 - e^{-t R/L}) while the back-EMF is still
// small, and the velocity settles where the back-EMF balances V with zero current, omega = V / Ke,
// i.e. v = V Ra ky / Ke [track/s] (relative 1e-6 after 40 mechanical time constants J R / (Kt Ke)
// = 7.2 ms).
TEST(VcmEmf, StepResponseMatchesElectricalAndBackEmfAnalytics) {
  auto m = make_plant_model(Config::load_file(kPlant));
  m->reset(0.0);
  const double V = 2.0, R = 6.5, L = 6.0e-4, Ke = 0.04756, Ra = 0.05;
  const double u[1] = {V}, d[1] = {0.0};
  m->advance(u, d, 1);
  EXPECT_NEAR(m->current() / (V / R * (1.0 - std::exp(-kTs * R / L))), 1.0, 2e-3);
  for (int k = 1; k < 8000; ++k) m->advance(u, d, 1);
  EXPECT_NEAR(m->velocity() / (V * Ra * kKy / Ke), 1.0, 1e-6);
  EXPECT_NEAR(m->current(), 0.0, 1e-6);
}

// The discrete model is the exact ZOH of eq. (1): one step from a state equals the matrix
// exponential evaluated independently by a 40-term Taylor series of the augmented matrix.
TEST(VcmEmf, DiscreteModelIsExactZoh) {
  auto m = make_plant_model(Config::load_file(kPlant));
  const auto& lin = dynamic_cast<const LinearPlantModel&>(*m);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(4, 4);
  M.topLeftCorner(3, 3) = lin.spec().continuous.A * kTs;
  M.topRightCorner(3, 1) = lin.spec().continuous.B * kTs;
  // Scaling and squaring: exp(M) = exp(M / 2^s)^(2^s).
  const int s = 10;
  const Eigen::MatrixXd Ms = M / std::pow(2.0, s);
  Eigen::MatrixXd E = Eigen::MatrixXd::Identity(4, 4), term = Eigen::MatrixXd::Identity(4, 4);
  for (int i = 1; i < 40; ++i) {
    term = term * Ms / i;
    E += term;
  }
  for (int i = 0; i < s; ++i) E = E * E;
  const DiscreteStateSpace d = m->linear_model();
  EXPECT_LE((Eigen::MatrixXd(d.A) - E.topLeftCorner(3, 3)).norm(),
            1e-9 * E.topLeftCorner(3, 3).norm());
  EXPECT_LE((Eigen::VectorXd(d.B) - E.topRightCorner(3, 1)).norm(),
            1e-9 * E.topRightCorner(3, 1).norm());
}

TEST(VcmEmf, RestsAtPosition) {
  auto m = make_plant_model(Config::load_file(kPlant));
  m->reset(1234.0);
  EXPECT_DOUBLE_EQ(m->position(), 1234.0);
  EXPECT_DOUBLE_EQ(m->velocity(), 0.0);
  const double u[1] = {0.0}, d[1] = {0.0};
  for (int k = 0; k < 100; ++k) m->advance(u, d, 1);
  EXPECT_DOUBLE_EQ(m->position(), 1234.0);
}

TEST(VcmEmf, BadInductanceNamesFileAndKey) {
  try {
    make_plant_model(Config::parse(
        "{model: vcm_emf, sample_time_s: 3.8e-5, input_limit: 12, inertia_kg_m2: 2.5e-6, "
        "torque_constant_nm_per_a: 0.04756, back_emf_v_s_per_rad: 0.04756, inductance_h: -1, "
        "coil_resistance_ohm: 6, arm_length_m: 0.05, tpi: 1e5}",
        "bad_vcm.yaml"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_vcm.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inductance_h"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hddservo::plant
