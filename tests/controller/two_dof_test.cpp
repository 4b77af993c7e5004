// 2-DOF tracking law on vcm_emf with the shim profile.
#include "controller/two_dof.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "plant/linear_model.hpp"
#include "plant/vcm_emf_model.hpp"

namespace hddservo::controller {
namespace {

const std::string kPlant = std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml";
const std::string kLaw = std::string(HDD_SOURCE_DIR) + "/config/controllers/two_dof_vcm.yaml";

std::unique_ptr<TwoDofLaw> make(const plant::PlantModel& m) {
  LawContext ctx{m.info(), m};
  return std::make_unique<TwoDofLaw>(load_two_dof(Config::load_file(kLaw), ctx));
}

// The feedback loop A - B K and the estimator error dynamics (I - L C) A are stable.
TEST(TwoDof, ClosedLoopAndEstimatorStable) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  const auto& p = law->params();
  const Eigen::MatrixXd A = p.plant.A, B = Eigen::VectorXd(p.plant.B), C = Eigen::RowVectorXd(p.plant.C);
  const Eigen::MatrixXd Acl = A - B * Eigen::RowVectorXd(p.K);
  const Eigen::MatrixXd Aest = (Eigen::MatrixXd::Identity(3, 3) - Eigen::VectorXd(p.L) * C) * A;
  for (auto v : Acl.eigenvalues()) EXPECT_LT(std::abs(v), 0.999);
  for (auto v : Aest.eigenvalues()) EXPECT_LT(std::abs(v), 0.999);
}

// Reference state built from a consistent trajectory of the model itself (a voltage pulse train, the
// shape of a seek): with an exact model, exact start and no noise the feedback never acts, so the head
// follows the reference to rounding (|r - y| < 1e-6 track) and u equals the feed-forward.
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

// With the plant's inertia 20 % above the design (the feed-forward then under-accelerates), the feedback
// still brings the head to the target: within 0.1 track 3 ms after the reference stops, and stays.
TEST(TwoDof, FeedbackCorrectsModelError) {
  auto design = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*design);
  // The same plant with J x 1.2 (built from the YAML's constants).
  plant::VcmEmfParams vp{2.5e-6 * 1.2, 0.04756, 0.04756, 6.0e-4, 6.0, 0.5, 0.05, 1e5 / 0.0254, 60.0 / 7200.0 / 220.0};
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
  LawContext ctx{m->info(), *m};
  try {
    load_two_dof(Config::parse("{law: two_dof, observer: {process_noise: 1, measurement_noise: 1}}", "bad_law.yaml"), ctx);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_law.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lqr"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hddservo::controller
