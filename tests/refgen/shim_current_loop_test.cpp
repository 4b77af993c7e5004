// The shim profile on a current-driven plant (ieej_v1 in seek mode): the design model behind a
// current loop (refgen/shim_morris.hpp, shim_model_current_loop) and the held-current feed-forward.
#include <gtest/gtest.h>

#include <cmath>

#include "common/discretize.hpp"
#include "plant/model.hpp"
#include "refgen/shim_morris.hpp"

namespace hddservo::refgen {
namespace {

const std::string kPlant = std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml";

std::unique_ptr<plant::PlantModel> seek_plant() {
  YAML::Node n = YAML::Clone(Config::load_file(kPlant).node());
  n["seek_mode"] = true;
  n["input_limit"] = 1.0;
  return plant::make_plant_model(Config(n, "ieej_v1 (seek, 1 A)", ""));
}

std::unique_ptr<SeekPlanner> planner(const plant::PlantModel& m, const std::string& extra = "") {
  return make_planner(
      Config::parse("{profile: shim, velocity_limit_track_per_s: 5.9055e6, current_limit_a: 0.9, "
                    "current_loop_hz: 600" +
                        extra + "}",
                    "shim_ieej.yaml"),
      m.design_model());
}

// The design model is eq. (1)'s structure with the coil replaced by a first-order current loop: its
// continuous matrices, and its ZOH against common/discretize on the same matrices.
TEST(ShimCurrentLoop, DesignModelIsTheRigidBodyBehindAFirstOrderCurrentLoop) {
  const double a = 3.745e9, wc = 2 * M_PI * 600.0, Ts = 3.787878787878788e-05;
  const ShimModel m = shim_model_current_loop(a, wc, Ts);
  EXPECT_DOUBLE_EQ(m.Ac(0, 1), 1.0 / Ts);
  EXPECT_DOUBLE_EQ(m.Ac(1, 2), a * Ts);
  EXPECT_DOUBLE_EQ(m.Ac(2, 2), -wc);
  EXPECT_DOUBLE_EQ(m.Bc(2), wc);
  // No back-EMF: holding any velocity takes no command (u_cv = 0).
  EXPECT_EQ(m.coast_voltage(100.0), 0.0);
  // Current after one sample of a unit command: 1 - e^{-wc Ts} (analytic).
  EXPECT_NEAR(m.Gamma(2), 1.0 - std::exp(-wc * Ts), 1e-12);
  EXPECT_THROW(shim_model_current_loop(a, 0.0, Ts), std::invalid_argument);
}

// Every length: the profile ends at the target at rest, never exceeds the current limit or the
// velocity limit, and its feed-forward, held over each sample on the rigid body y'' = a i,
// reproduces the profile's velocity at every sample (to 1e-6 relative of the peak velocity).
// Positions: the held current advances y by the trapezoid T (v_k + v_{k+1}) / 2, the design model
// by the integral of v, which is the trapezoid minus (T^3 / 12) a i' (to leading order); so the gap
// r - y at sample k is
// -(a T^2 / 12) i(k) from rest (0.45 track/A here) and is down to the final current's share at the
// end. Asserted: that expression within 5 % + 1e-6 track at every sample, the last one included,
// where the final current is within the 0.01 A tolerance (gap <= 4.5e-3 track).
TEST(ShimCurrentLoop, HeldCurrentFeedforwardReproducesTheProfileOnTheRigidBody) {
  auto m = seek_plant();
  auto p = planner(*m);
  const double a = plant::measured_acceleration_constant(*m);
  EXPECT_NEAR(a / (951.2 * 3.937e6), 1.0, 1e-4);  // Kp = (Kf/m) / Tp
  const double T = m->info().sample_time_s;
  for (double D : {1.0, 10.0, 100.0, 1000.0, 10000.0, -3000.0}) {
    std::vector<ReferenceSample> prof;
    p->plan(20000.0, 20000.0 + D, prof);
    ASSERT_GT(prof.size(), 3u);
    EXPECT_NEAR(prof.back().position, 20000.0 + D, 0.05) << D;
    EXPECT_NEAR(prof.back().velocity, 0.0, 50.0) << D;
    double y = 20000.0, v = 0.0, vpeak = 0.0, worst_v = 0.0;
    for (size_t k = 0; k < prof.size(); ++k) {
      EXPECT_LE(std::abs(prof[k].feedforward), 0.9 + 1e-9) << D << " k " << k;
      EXPECT_LE(std::abs(prof[k].velocity), 5.9055e6) << D;
      vpeak = std::max(vpeak, std::abs(prof[k].velocity));
      worst_v = std::max(worst_v, std::abs(v - prof[k].velocity));
      const double predicted_gap = -a * T * T / 12.0 * prof[k].current;
      EXPECT_NEAR(prof[k].position - y, predicted_gap, 0.05 * std::abs(predicted_gap) + 1e-6)
          << D << " k " << k;
      // Exact ZOH of the rigid body over one sample.
      y += v * T + 0.5 * a * T * T * prof[k].feedforward;
      v += a * T * prof[k].feedforward;
    }
    EXPECT_LT(worst_v, 1e-6 * vpeak) << D;
    EXPECT_LE(std::abs(prof.back().current), 0.01) << D;
  }
}

TEST(ShimCurrentLoop, KeysOfTheOtherDriveAreRefusedByName) {
  auto m = seek_plant();
  try {
    planner(*m, ", voltage_limit_v: 11");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("shim_ieej.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("voltage_limit_v: expected current_limit_a"),
              std::string::npos)
        << e.what();
  }
  try {
    make_planner(
        Config::parse("{profile: shim, velocity_limit_track_per_s: 5.9e6, current_limit_a: 0.9}",
                      "no_loop.yaml"),
        m->design_model());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("current_loop_hz"), std::string::npos) << e.what();
  }
  try {
    make_planner(Config::parse("{profile: shim, velocity_limit_track_per_s: 5.9e6, "
                               "current_limit_a: 1.5, current_loop_hz: 600}",
                               "over.yaml"),
                 m->design_model());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("current_limit_a"), std::string::npos) << e.what();
  }
  auto vcm = plant::make_plant_model(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml"));
  try {
    make_planner(
        Config::parse("{profile: shim, velocity_limit_track_per_s: 5.9e6, current_loop_hz: 600}",
                      "vcm.yaml"),
        vcm->design_model());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("current_loop_hz: applies to a current-driven plant only"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hddservo::refgen
