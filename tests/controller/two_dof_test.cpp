// 2-DOF tracking law on vcm_emf with the shim profile.
#include "controller/two_dof.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "control_ahead_check.hpp"
#include "plant/linear_model.hpp"
#include "plant/vcm_emf_model.hpp"

namespace hddservo::controller {
namespace {

const std::string kPlant = std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml";
const std::string kLaw = std::string(HDD_SOURCE_DIR) + "/config/controllers/two_dof_vcm.yaml";

std::unique_ptr<TwoDofLaw> make(const plant::PlantModel& m) {
  LawContext ctx(m.design_model());
  return std::make_unique<TwoDofLaw>(load_two_dof(Config::load_file(kLaw), ctx));
}

// The feedback loop A - B K and the estimator error dynamics (I - L C) A are stable.
TEST(TwoDof, ClosedLoopAndEstimatorStable) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  const auto& p = law->params();
  const Eigen::MatrixXd A = p.plant.A, B = Eigen::VectorXd(p.plant.B),
                        C = Eigen::RowVectorXd(p.plant.C);
  const Eigen::MatrixXd Acl = A - B * Eigen::RowVectorXd(p.K);
  const Eigen::MatrixXd Aest = (Eigen::MatrixXd::Identity(3, 3) - Eigen::VectorXd(p.L) * C) * A;
  for (auto v : Acl.eigenvalues()) EXPECT_LT(std::abs(v), 0.999);
  for (auto v : Aest.eigenvalues()) EXPECT_LT(std::abs(v), 0.999);
}

// Reference state built from a consistent trajectory of the model itself (a voltage pulse train,
// the shape of a seek): with an exact model, exact start and no noise the feedback never acts, so
// the head follows the reference to rounding (|r - y| < 1e-6 track) and u equals the feed-forward.
TEST(TwoDof, ExactModelFollowsConsistentReferenceExactly) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto ref_model = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  m->reset(500.0);
  ref_model->reset(500.0);
  law->reset(500.0);
  ControlOutput out;
  const double d[1] = {0.0};
  double worst = 0.0, worst_u = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double uff = k < 20 ? 10.0 : (k < 40 ? -9.0 : 0.0);
    ControlInput in;
    in.seq = k;
    in.measured = m->position();
    in.reference.position = ref_model->position();
    in.reference.velocity = ref_model->velocity();
    in.reference.current = ref_model->current();
    in.reference.feedforward = uff;
    ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
    worst = std::max(worst, std::abs(in.measured - in.reference.position));
    worst_u = std::max(worst_u, std::abs(out.u[0] - uff));
    const double u[1] = {out.u[0]}, ur[1] = {uff};
    m->advance(u, d, 1);
    ref_model->advance(ur, d, 1);
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_u, 1e-6);
}

// Control-ahead: with an exact model, exact start and no noise every measurement equals the
// estimator's prediction, so the predictions u_ahead[h] sent with u_k are the controls u_{k+1+h}
// the law then computes (to 1e-9 V), h = 0..7, given the references ahead; the reference is a step
// the model cannot follow, so the feedback (and the predictions) are busy.
TEST(TwoDof, ControlAheadPredictionsAreTheNextControlsWhenMeasurementsAreAsPredicted) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  m->reset(500.0);
  law->reset(500.0);
  const double d[1] = {0.0};
  auto ref = [](int k) {
    Reference r;
    r.position = k < 10 ? 500.0 : 502.0;
    r.feedforward = k == 10 ? 1.0 : 0.0;
    return r;
  };
  const ControlAheadRecord rec = record_control_ahead(
      *law, 300, ref, [&] { return m->position(); },
      [&](double u) {
        const double uu[1] = {std::clamp(u, -12.0, 12.0)};
        m->advance(uu, d, 1);
      });
  EXPECT_GT(rec.largest_u, 0.5);
  EXPECT_LT(rec.worst_mismatch(), 1e-9);
}

// A controller miss of 12 and of 20 samples, longer than the plan, two samples into a 2-track step
// from track 500, none of whose positions reached it (control_ahead_check.hpp): the plant ran every
// period of the gap, the answer's eight predictions, then the last one held. The predictions sent
// from the gap on are the controls the law then computes on the plant, as the plant applies them
// (clamped to the amplifier's +-12 V), to 1e-9 V, and none lies outside the limit: the Kalman
// predictor ran every period the plant ran, the plan and then the held input.
TEST(TwoDof,
     AfterAMissLongerThanThePlanThePredictionsAreTheControlsToComeWithinTheAmplifiersLimit) {
  for (const int64_t gap : {12, 20}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    auto m = plant::make_plant_model(Config::load_file(kPlant));
    auto law = make(*m);
    const double limit = m->info().input_limit;
    ASSERT_GT(limit, 0.0);
    m->reset(500.0);
    law->reset(500.0);
    const double d[1] = {0.0};
    auto ref = [](int k) {
      Reference r;
      r.position = k < 10 ? 500.0 : 502.0;
      r.feedforward = k == 10 ? 1.0 : 0.0;
      return r;
    };
    const ControlAheadRecord rec = record_control_ahead_across_a_hold(
        *law, 12, gap, 300, ref, [&] { return m->position(); },
        [&](const double* u, int) {
          const double uu[1] = {std::clamp(u[0], -limit, limit)};
          m->advance(uu, d, 1);
        });
    EXPECT_GT(rec.largest_u, 1e-3);
    EXPECT_LT(rec.worst_mismatch_with_the_applied(limit), 1e-9);
    EXPECT_NEAR(m->position(), 502.0, 0.01);
  }
}

// With the plant's inertia 20 % above the design (the feed-forward then under-accelerates), the
// feedback still brings the head to the target: within 0.1 track 3 ms after the reference stops,
// and stays.
TEST(TwoDof, FeedbackCorrectsModelError) {
  auto design = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*design);
  // The same plant with J x 1.2 (built from the YAML's constants).
  plant::VcmEmfParams vp{
      2.5e-6 * 1.2, 0.04756, 0.04756, 6.0e-4, 6.0, 0.5, 0.05, 1e5 / 0.0254, 60.0 / 7200.0 / 220.0};
  plant::LinearPlantSpec s = dynamic_cast<const plant::LinearPlantModel&>(*design).spec();
  s.continuous = plant::vcm_emf_continuous(vp);
  plant::LinearPlantModel real(s);
  auto ref_model = plant::make_plant_model(Config::load_file(kPlant));
  real.reset(0.0);
  ref_model->reset(0.0);
  law->reset(0.0);
  ControlOutput out;
  const double d[1] = {0.0};
  const int n = 40 + static_cast<int>(3e-3 / vp.sample_time_s);
  double final_target = 0.0;
  for (int k = 0; k < n + 200; ++k) {
    const double uff = k < 20 ? 10.0 : (k < 40 ? -9.0 : 0.0);
    if (k == 40) final_target = ref_model->position();
    ControlInput in;
    in.measured = real.position();
    in.reference.position = ref_model->position();
    in.reference.velocity = ref_model->velocity();
    in.reference.current = ref_model->current();
    in.reference.feedforward = uff;
    law->update(in, out);
    if (k >= n) {
      EXPECT_NEAR(real.position(), ref_model->position(), 0.1) << k;
    }
    const double u[1] = {std::clamp(out.u[0], -12.0, 12.0)}, ur[1] = {uff};
    real.advance(u, d, 1);
    ref_model->advance(ur, d, 1);
  }
  EXPECT_GT(final_target, 10.0);  // the pulse train moved the reference
}

TEST(TwoDof, NonFiniteInputIsBadInput) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  law->reset(0.0);
  ControlInput in;
  in.measured = std::nan("");
  ControlOutput out;
  EXPECT_EQ(law->update(in, out), UpdateStatus::bad_input);
  EXPECT_EQ(out.u[0], 0.0);
}

TEST(TwoDof, MissingLqrSectionNamesKey) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  LawContext ctx(m->design_model());
  try {
    load_two_dof(Config::parse("{law: two_dof, observer: {process_noise: 1, measurement_noise: 1}}",
                               "bad_law.yaml"),
                 ctx);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_law.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lqr"), std::string::npos) << e.what();
  }
}

// design_model: rigid_body on ieej_v1 (seek mode, n_u = 2, 10 us input delay): the law against a
// plant that IS its design model (sub-sample steps with u held over the sample, the law's own
// notches on the input) returns from a 5-track error to within 1e-6 track and settles u, so the
// lifted LQR / Kalman design is stable in the way the law applies it; and the reference map inverts
// the rows it was built on.
TEST(TwoDofRigidBody, LiftedDesignIsStableOnItsOwnModel) {
  YAML::Node pn = YAML::Clone(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml").node());
  pn["seek_mode"] = true;
  auto m = plant::make_plant_model(Config(pn, "ieej_v1 seek", ""));
  const Config lc =
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/controllers/two_dof_ieej.yaml");
  const TwoDofParams p = load_two_dof(lc, LawContext(m->design_model()));
  ASSERT_EQ(p.plant.order(), 3);  // position, velocity, delayed input
  ASSERT_EQ(p.substeps, 2);
  EXPECT_NEAR(p.plant.sample_time_s, m->info().sample_time_s / 2, 1e-18);
  // S M = I on (position, velocity, current = delayed input).
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(3, 3);
  S(0, 0) = S(1, 1) = S(2, 2) = 1.0;
  EXPECT_LT((S * Eigen::MatrixXd(p.M) - Eigen::MatrixXd::Identity(3, 3)).norm(), 1e-12);
  TwoDofLaw law(p);
  law.reset(100.0);
  Vec x = Vec::Zero(3), next = Vec::Zero(3);
  x(0) = 105.0;  // 5 tracks off, at rest
  ControlOutput out;
  double late_error = 0.0, late_u = 0.0, early_u = 0.0, prediction_error = 0.0;
  double predicted[kMaxSubsteps] = {};
  for (int k = 0; k < 4000; ++k) {
    ControlInput in;
    in.seq = k;
    in.measured = p.plant.C.dot(x);
    in.reference.position = k < 2000 ? 100.0 : 101.0;  // a step at k = 2000 wakes the loop again
    Reference next_ref = in.reference;
    next_ref.position = k + 1 < 2000 ? 100.0 : 101.0;
    in.ahead = &next_ref;
    in.ahead_count = 1;
    ASSERT_EQ(law.update(in, out), UpdateStatus::ok);
    // Control-ahead through the input notches: once the estimate has converged onto the (exact)
    // model the measurement is as predicted and u_ahead[0] of k is u of k + 1, sub-sample by
    // sub-sample.
    if (k > 1900 && k < 2400)
      for (int i = 0; i < out.n_u; ++i)
        prediction_error = std::max(prediction_error, std::abs(out.u[i] - predicted[i]));
    for (int i = 0; i < out.n_u; ++i) predicted[i] = out.u_ahead[0][i];
    if (k > 2000 && k < 2400) early_u = std::max(early_u, std::abs(out.u[0]));
    for (int i = 0; i < out.n_u; ++i) p.plant.step(x, out.u[i], next);
    if (k >= 1500 && k < 2000)
      late_error = std::max(late_error, std::abs(p.plant.C.dot(x) - 100.0));
    if (k >= 1500 && k < 2000) late_u = std::max(late_u, std::abs(out.u[0]));
  }
  EXPECT_LT(late_error, 1e-6);
  EXPECT_LT(late_u, 1e-9);
  EXPECT_GT(early_u, 1e-4);                                    // the step made the loop work ...
  EXPECT_LT(prediction_error, 1e-9 * std::max(1.0, early_u));  // ... and the prediction held
}

// Gaps inside the control-ahead horizon (control_ahead_check.hpp): on the IEEJ seek design (four
// input notches at T/2, the references through the same notches), during a ramp of the reference
// and after it, the law told `skipped` answers after each gap as the law told every sample of it
// with the measurement it expected (to 1e-9 of the largest output, 0.032 A): its estimate, its
// input notches and its reference notches went through the gap with the plan it sent. Holding the
// last input through the gap with the notches left as they were is off by 1.6e-3 A, 5 % of it
// (measured).
TEST(TwoDofRigidBody, GapsRunThePlanThroughTheEstimateAndEveryNotch) {
  YAML::Node pn = YAML::Clone(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml").node());
  pn["seek_mode"] = true;
  auto m = plant::make_plant_model(Config(pn, "ieej_v1 seek", ""));
  const TwoDofParams p = load_two_dof(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/controllers/two_dof_ieej.yaml"),
      LawContext(m->design_model()));
  ASSERT_FALSE(p.notches.empty());
  ASSERT_EQ(p.substeps, 2);
  TwoDofLaw law(p);
  const double rate = 1.0 / (p.plant.sample_time_s * p.substeps);  // [1/s]
  auto ref = [rate](int k) {  // 0.05 track per sample from k = 10 to 50: 2 tracks
    Reference r;
    const int ramp = std::clamp(k - 10, 0, 40);
    r.position = 100.0 + 0.05 * ramp;
    r.velocity = k >= 10 && k < 50 ? 0.05 * rate : 0.0;
    r.feedforward = k == 10 ? 0.05 : (k == 49 ? -0.05 : 0.0);
    return r;
  };
  const auto limit = [&](double u) {
    return p.input_limit > 0.0 ? std::clamp(u, -p.input_limit, p.input_limit) : u;
  };
  Vec x = Vec::Zero(3), next = Vec::Zero(3);
  double last_applied[kMaxSubsteps] = {};
  const GapComparison c = compare_gaps_with_the_law_told_every_sample(
      law, 100.0, 400, ref, {20, 35, 150}, {2, 5, kMaxAhead},
      [&] {
        x = Vec::Zero(3);
        x(0) = 100.0;
      },
      [&] { return p.plant.C.dot(x); },
      [&](const double* u, int n_u) {
        for (int i = 0; i < n_u; ++i) {
          last_applied[i] = limit(u[i]);
          p.plant.step(x, last_applied[i], next);
        }
      },
      [&] {  // the law's prior for the next sample: its estimate predicted with what it applied
        Vec e = law.estimate();
        for (int i = 0; i < p.substeps; ++i) p.plant.step(e, last_applied[i], next);
        return p.plant.C.dot(e);
      });
  EXPECT_EQ(c.compared, 400 - 2 - 5 - kMaxAhead);
  EXPECT_GT(c.largest, 1e-3);
  EXPECT_LT(c.worst, 1e-9 * c.largest);
}

TEST(TwoDofRigidBody, KeysOfTheOtherDesignModelAreRefused) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  const std::string text =
      "law: two_dof\nlqr: {q_position: 1, r_input: 1}\nobserver: {process_noise: 1, "
      "measurement_noise: 1}\n";
  try {
    load_two_dof(
        Config::parse(text + "notches: [{frequency_hz: 4100, depth_db: 18, width_hz: 6000}]\n",
                      "td.yaml"),
        LawContext(m->design_model()));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("td.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("notches: applies to design_model: rigid_body only"),
              std::string::npos)
        << e.what();
  }
  try {
    load_two_dof(Config::parse(text + "design_model: rigid\n", "td.yaml"),
                 LawContext(m->design_model()));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "td.yaml:4: design_model: expected one of plant, rigid_body, got \"rigid\"");
  }
}

}  // namespace
}  // namespace hddservo::controller
