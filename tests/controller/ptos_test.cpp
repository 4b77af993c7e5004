// PTOS (CNF paper eqs. (45)-(46)), its design function, and the velocity estimator (47).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "controller/ptos.hpp"
#include "controller/velocity_estimator.hpp"
#include "plant/emulator.hpp"

namespace hddservo::controller {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

std::unique_ptr<plant::PlantModel> load_plant(const std::string& name) {
  return plant::make_plant_model(Config::load_file(kRoot + "/config/plants/" + name + ".yaml"));
}

TEST(Ptos, DesignReproducesThePapersParameters) {
  // With the paper's a, u_max, alpha and the bandwidth implied by k1 (w^2 = a k1), Workman's
  // continuity conditions give k2 and y_l; the paper prints them rounded: 0.2 % tolerance.
  const PtosParams paper = paper_ptos_params();
  const double w = std::sqrt(paper.acceleration_constant * paper.k1);
  const PtosParams d = design_ptos(paper.acceleration_constant, paper.u_max, w, paper.alpha);
  EXPECT_NEAR(d.k1, paper.k1, 1e-12);
  EXPECT_NEAR(d.k2 / paper.k2, 1.0, 2e-3);
  EXPECT_NEAR(d.linear_region / paper.linear_region, 1.0, 2e-3);
  EXPECT_NEAR(w / (2.0 * M_PI), 169.9, 0.1);  // Hz
}

TEST(Ptos, DesignedCurveIsContinuousWithContinuousSlope) {
  const PtosParams d = design_ptos(3.745e9, 1.0, 2.0 * M_PI * 500.0, 0.7);
  const double yl = d.linear_region, h = 1e-7 * yl;
  const double below = ptos_f(d, yl), above = ptos_f(d, yl + h);
  EXPECT_NEAR(above / below, 1.0, 1e-6);
  const double slope_below = (ptos_f(d, yl) - ptos_f(d, yl - h)) / h;
  const double slope_above = (ptos_f(d, yl + 2 * h) - ptos_f(d, yl + h)) / h;
  EXPECT_NEAR(slope_above / slope_below, 1.0, 1e-4);
  EXPECT_DOUBLE_EQ(ptos_f(d, -2.0 * yl), -ptos_f(d, 2.0 * yl));  // odd
}

TEST(Ptos, LinearRegionIsPdAndOutputIsBounded) {
  const PtosParams p = paper_ptos_params();
  // |e| <= y_l and unsaturated: u = k1 e - k2 v.
  EXPECT_NEAR(ptos_u(p, 10.0, 2000.0), p.k1 * 10.0 - p.k2 * 2000.0, 1e-12);
  for (double e : {-1e4, -300.0, -169.0, 0.0, 169.0, 300.0, 1e4})
    for (double v : {-1e6, -1e5, 0.0, 1e5, 1e6}) EXPECT_LE(std::abs(ptos_u(p, e, v)), p.u_max);
  EXPECT_DOUBLE_EQ(ptos_u(p, 1e4, 0.0), p.u_max);
}

TEST(VelocityEstimator, DerivedCoefficientsArePapers) {
  // Eq. (47): 5121 / (z - 0.6) and 4000 (z - 1) / (z - 0.6) for a = 6.4013e7, T = 1e-4.
  const VelocityEstimatorParams p = design_velocity_estimator(6.4013e7, 1e-4, 0.6);
  EXPECT_NEAR(p.position_gain, 4000.0, 1e-9);
  EXPECT_NEAR(p.input_gain, 5121.0, 0.05);
}

TEST(VelocityEstimator, DeadBeatIsExactAndPaperPoleDecaysAtPointSix) {
  // On the exact rigid body (cnf_rigid, eq. (40)) under a varying input: with pole 0 the estimate
  // equals the true velocity from the first step on; with pole 0.6 the error shrinks by 0.6 per
  // sample.
  for (double pole : {0.0, 0.6}) {
    plant::PlantEmulator emu(load_plant("cnf_rigid"), plant::DisturbanceSet{});
    const VelocityEstimatorParams p = design_velocity_estimator(6.4013e7, 1e-4, pole);
    VelocityEstimator est(p);
    est.reset(emu.start(0.0).measured);
    ControlOutput out;
    double prev_err = 0.0;
    for (int k = 0; k < 40; ++k) {
      out.u[0] = 2.0 * std::sin(0.3 * k);
      const plant::PlantSample& s = emu.step(&out);
      const double err = est.update(s.measured, out.u[0]) - s.velocity;
      const double scale = 1e-9 * (1.0 + std::abs(s.velocity));
      if (pole == 0.0) {
        EXPECT_NEAR(err, 0.0, scale) << "k = " << k;
      } else if (k > 0) {
        EXPECT_NEAR(err, 0.6 * prev_err, scale) << "k = " << k;
      }
      prev_err = err;
    }
  }
}

TEST(VelocityEstimator, LagModelIsExactOnTheCoilWithoutBackEmf) {
  // vcm_emf with Ke = 0 is the rigid body y'' = a R i driven through L di/dt + R i = u: the lag
  // model of the header with tau = L / R. With pole 0 its estimate equals the true velocity from
  // the first step on, under an input that keeps the current far from steady state; without the lag
  // model (tau = 0, the paper's (47)) the dead-beat estimate is off by more than 10 % of the
  // velocity scale.
  YAML::Node n = YAML::LoadFile(kRoot + "/config/plants/vcm_emf.yaml");
  n["back_emf_v_s_per_rad"] = 0.0;
  const Config c(n, "vcm_emf_no_emf", "");
  const double R = c.number("coil_resistance_ohm") + c.number("sense_resistance_ohm");
  const double tau = c.number("inductance_h") / R;
  const double a = c.number("torque_constant_nm_per_a") * c.number("arm_length_m") /
                   c.number("inertia_kg_m2") * (c.number("tpi") / 0.0254) / R;  // [track/(s^2 V)]
  for (double lag : {tau, 0.0}) {
    plant::PlantEmulator emu(plant::make_plant_model(c), plant::DisturbanceSet{});
    const double T = emu.info().sample_time_s;
    VelocityEstimator est(design_velocity_estimator(a, T, 0.0, lag));
    est.reset(emu.start(0.0).measured);
    ControlOutput out;
    double worst = 0.0, vmax = 0.0;
    for (int k = 0; k < 60; ++k) {
      out.u[0] = 6.0 * std::sin(0.7 * k);  // period 9 samples, against tau = 2.4 samples
      const plant::PlantSample& s = emu.step(&out);
      worst = std::max(worst, std::abs(est.update(s.measured, out.u[0]) - s.velocity));
      vmax = std::max(vmax, std::abs(s.velocity));
    }
    if (lag > 0.0) {
      EXPECT_LE(worst, 1e-9 * vmax) << "lag model";
    } else {
      EXPECT_GT(worst, 0.1 * vmax) << "no lag model";
    }
  }
}

TEST(VelocityEstimator, ZeroLagIsThePapersEstimator) {
  const VelocityEstimatorParams p = design_velocity_estimator(6.4013e7, 1e-4, 0.6, 0.0);
  EXPECT_EQ(p.lag_gain, 0.0);
  EXPECT_EQ(p.input_lag_s, 0.0);
  const VelocityEstimatorParams q = load_velocity_estimator(
      Config::parse("{pole: 0.6, position_gain: 4000, input_gain: 5121}", "e.yaml"), 6.4013e7,
      1e-4);
  EXPECT_EQ(q.lag_gain, 0.0);
  EXPECT_EQ(q.position_gain, 4000.0);
}

TEST(VelocityEstimator, MeasuredAccelerationConstant) {
  // The 4th-order model (4) and its rigid body have the same a = 6.4013e7 um/(s^2 V); 1e-5
  // relative.
  EXPECT_NEAR(measured_acceleration_constant(*load_plant("cnf_st31276a")) / 6.4013e7, 1.0, 1e-5);
  EXPECT_NEAR(measured_acceleration_constant(*load_plant("cnf_rigid")) / 6.4013e7, 1.0, 1e-5);
}

// The estimator (47) is fed sat(u), the input the amplifier applies, not the law's u: with u_max =
// 3 over an amplifier limit of 1, a first sample far from the target gives u = 3, and the second
// sample's estimate is v = p 0 + b_u sat(u) + L (y_1 - y_0) = b_u 1 + L y_1, which the second
// output (linear region, unsaturated) shows: u_2 = ptos_u(e_2, v), computed here from the
// estimator's coefficients.
TEST(Ptos, TheEstimatorIsFedTheInputTheAmplifierApplied) {
  PtosLawConfig c;
  c.ptos = paper_ptos_params();
  ASSERT_EQ(c.ptos.u_max, 3.0);
  c.sample_time_s = 1e-4;
  c.input_limit = 1.0;
  c.estimator = design_velocity_estimator(c.ptos.acceleration_constant, c.sample_time_s, 0.6);
  PtosLaw law(c);
  law.reset(0.0);
  ControlInput in;
  ControlOutput out;
  in.measured = 0.0;
  in.reference.target = 1e4;
  ASSERT_EQ(law.update(in, out), UpdateStatus::ok);
  ASSERT_EQ(out.u[0], 3.0) << "u_max, past the amplifier's limit";
  const double y1 = 0.5, e2 = 5.0;
  in.seq = 1;
  in.measured = y1;
  in.reference.target = y1 + e2;
  ASSERT_EQ(law.update(in, out), UpdateStatus::ok);
  const double v_sat = c.estimator.input_gain * 1.0 + c.estimator.position_gain * y1;
  const double v_unsat = c.estimator.input_gain * 3.0 + c.estimator.position_gain * y1;
  const double expected = ptos_u(c.ptos, e2, v_sat);
  ASSERT_LT(std::abs(expected), c.ptos.u_max) << "unsaturated: the estimate shows in u";
  ASSERT_GT(std::abs(ptos_u(c.ptos, e2, v_unsat) - expected), 1e-3);
  EXPECT_NEAR(out.u[0], expected, 1e-12 * std::max(1.0, std::abs(expected)));
}

TEST(Ptos, YamlErrorsNameFileAndKey) {
  auto model = load_plant("cnf_st31276a");
  const LawContext ctx(model->design_model());
  try {
    load_ptos(
        Config::parse("law: ptos\ngains: { k1: 0.0178, k2: -1, alpha: 0.62, linear_region: 168 }\n",
                      "bad_ptos.yaml"),
        ctx);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_ptos.yaml:2: gains.k2: expected"), std::string::npos)
        << e.what();
  }
  try {
    load_ptos(
        Config::parse("law: ptos\ndesign: { bandwidth_hz: 150, discount_factor: 0.6 }\ngains: {}\n",
                      "two.yaml"),
        ctx);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("exactly one of 'gains' and 'design'"), std::string::npos)
        << e.what();
  }
}

TEST(Ptos, ClosedLoopOnPapersModelReachesTarget) {
  auto model = load_plant("cnf_st31276a");
  const LawContext ctx(model->design_model());
  PtosLaw law(load_ptos(Config::load_file(kRoot + "/config/controllers/ptos.yaml"), ctx));
  plant::PlantEmulator emu(std::move(model), plant::DisturbanceSet{});
  const plant::PlantSample* s = &emu.start(0.0);
  law.reset(0.0);
  ControlInput in;
  in.reference.target = 300.0;
  in.reference.seek_id = 1;
  ControlOutput out;
  double peak = 0.0;
  for (int k = 0; k < 300; ++k) {  // 30 ms
    in.seq = k;
    in.measured = s->measured;
    ASSERT_EQ(law.update(in, out), UpdateStatus::ok);
    peak = std::max(peak, std::abs(out.u[0]));
    s = &emu.step(&out);
  }
  EXPECT_NEAR(s->true_position, 300.0, 0.05);  // um, after 30 ms at rest
  EXPECT_NEAR(peak, 3.0, 1e-12);               // the seek uses the full +-3 V
}

}  // namespace
}  // namespace hddservo::controller
