// law: state_space (controller/state_space.hpp): the IEEJ example law as one lifted realization
// answers as ieej_baseline does, sample by sample; its loop model is ieej_baseline's; its
// control-ahead predictions are the answers it then gives on a plant that follows its estimator;
// update() allocates nothing; and every bad law file is refused at its key's line with the file's
// name.
#include "controller/state_space.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>

#include "common/rt_loop.hpp"
#include "controller/ieej_baseline.hpp"
#include "controller/loop_model.hpp"
#include "plant/model.hpp"
#include "tests/controller/control_ahead_check.hpp"
#include "tests/controller/ieej_as_state_space.hpp"

namespace hddservo::controller {
namespace {

const std::string kPlantYaml = std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml";
const std::string kSkeletonPlant =
    std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml";
const std::string kExampleYaml =
    std::string(HDD_SOURCE_DIR) + "/config/controllers/ieej_baseline.yaml";

std::unique_ptr<plant::PlantModel> ieej_plant() {
  return plant::make_plant_model(Config::load_file(kPlantYaml));
}

Config example_as_state_space(double Ts) {
  return Config::parse(test::ieej_example_state_space_yaml(Config::load_file(kExampleYaml), Ts),
                       "ieej_ss.yaml");
}

// The measurement sequence both laws are fed: a random walk around a few tracks, with a stall every
// 97 samples (skipped = 3) so that the gap rule is compared too.
struct Stimulus {
  std::mt19937_64 rng{7};
  std::normal_distribution<double> step{0.0, 0.05};
  double y = 0.0;
  ControlInput next(int k) {
    y += step(rng);
    ControlInput in;
    in.seq = k;
    in.measured = y;
    in.reference.position = (k / 2000) % 2 == 0 ? 0.0 : 1.5;
    in.skipped = k % 97 == 0 && k > 0 ? 3 : 0;
    return in;
  }
};

// ieej_baseline and the same law as one 10-state lifted realization
// (tests/controller/ieej_as_state_space.hpp) give the same sub-sample currents for 20,000 samples
// of random measurements and reference steps, to 1e-12 of the largest current (the realizations
// differ, so rounding does: measured 6.3e-13 A of 2.03 A).
TEST(StateSpace, TheIeejExampleAsOneRealizationAnswersAsIeejBaselineSampleBySample) {
  auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  auto baseline = make_law(Config::load_file(kExampleYaml), ctx);
  auto ss = make_law(example_as_state_space(ctx.plant.sample_time_s), ctx);
  ASSERT_EQ(ss->name(), "state_space");
  baseline->reset(0.0);
  ss->reset(0.0);
  Stimulus stim;
  double worst = 0.0, largest = 0.0;
  int predictions = 0;
  for (int k = 0; k < 20000; ++k) {
    const ControlInput in = stim.next(k);
    ControlOutput a, b;
    ASSERT_EQ(baseline->update(in, a), UpdateStatus::ok);
    ASSERT_EQ(ss->update(in, b), UpdateStatus::ok);
    ASSERT_EQ(a.n_u, 2);
    ASSERT_EQ(b.n_u, 2);
    predictions += b.n_ahead;
    for (int i = 0; i < 2; ++i) {
      worst = std::max(worst, std::abs(a.u[i] - b.u[i]));
      largest = std::max(largest, std::abs(a.u[i]));
    }
  }
  EXPECT_GT(largest, 0.01);
  EXPECT_LE(worst, 1e-12 * largest) << "worst " << worst << " A of " << largest << " A";
  std::printf("state_space vs ieej_baseline: worst |u difference| %.3g A of %.3g A\n", worst,
              largest);
  // ieej_v1's track-following model has a 90 Hz spring, not a rigid body at low frequency: the law
  // predicts on the plant's design model, every answer with the whole horizon.
  EXPECT_EQ(predictions, 20000 * kMaxAhead);
}

// On ieej_v1 (no rigid body) the control-ahead predictions come from the law's own state and the
// plant's design model: each answer's u_ahead equals the recursion x' = A x + B w, v = C x + D w
// run on from the law's state with y_{k+1+h} = C_p xbar_{k+1+h}, xbar stepped by the design model
// with the predicted sub-sample inputs, from the law's xbar_{k+1} (state_space.hpp), computed here
// with plain loops. The loop is closed around the design model itself with sensor noise and an
// input disturbance (so the estimator's corrections matter), the reference stepping by 1 track
// every 400 samples.
TEST(StateSpace, PredictsOnIeejFromItsStateAndTheDesignModel) {
  auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  auto law_ptr = make_law(example_as_state_space(ctx.plant.sample_time_s), ctx);
  auto& law = dynamic_cast<StateSpaceLaw&>(*law_ptr);
  const StateSpaceParams& p = law.params();
  const DiscreteStateSpace& P = ctx.model.discrete;  // one sub-sample Tu
  ASSERT_EQ(p.substeps, 2);
  ASSERT_EQ(p.outputs(), 2);
  ASSERT_EQ(p.prediction_acceleration_constant, 0.0);
  const int n = p.order(), np = P.order();
  law.reset(0.0);
  const auto ref = [](int k) {
    Reference r;
    r.position = (k / 400) % 2 == 0 ? 0.0 : 1.0;
    return r;
  };
  std::mt19937_64 rng(3);
  std::normal_distribution<double> sensor(0.0, 0.015), force(0.0, 1e-3);
  Eigen::VectorXd xt = Eigen::VectorXd::Zero(np);  // the plant's true state
  double worst = 0.0, largest = 0.0;
  int predictions = 0;
  int64_t allocations = 0;
  for (int k = 0; k < 3000; ++k) {
    Reference ahead[kMaxAhead];
    const ControlInput in =
        input_with_references_ahead(k, P.C.dot(Vec(xt)) + sensor(rng), ref, ahead);
    ControlOutput out;
    alloc_counter::arm_this_thread();  // the design-model predictor allocates nothing either
    const int64_t before = alloc_counter::this_thread_count();
    const UpdateStatus status = law.update(in, out);
    allocations += alloc_counter::this_thread_count() - before;
    alloc_counter::disarm_this_thread();
    ASSERT_EQ(status, UpdateStatus::ok) << k;
    ASSERT_EQ(out.n_ahead, kMaxAhead) << k;
    // The independent prediction: the matrices' state x_{k+1} and the model's xbar_{k+1} as the law
    // left them.
    Eigen::VectorXd x = Eigen::VectorXd(law.state()),
                    xb = Eigen::VectorXd(law.predicted_plant_state());
    ASSERT_EQ(xb.size(), np);
    for (int h = 0; h < kMaxAhead; ++h) {
      double y = 0.0;
      for (int j = 0; j < np; ++j) y += P.C(j) * xb(j);
      const double e = ahead[h].position - y;  // w = [error]
      Eigen::VectorXd next = Eigen::VectorXd::Zero(n);
      for (int i = 0; i < 2; ++i) {
        double v = p.D(i, 0) * e;
        for (int j = 0; j < n; ++j) v += p.C(i, j) * x(j);
        ASSERT_TRUE(std::isfinite(out.u_ahead[h][i]));
        worst = std::max(worst, std::abs(out.u_ahead[h][i] - v));
        largest = std::max(largest, std::abs(v));
        Eigen::VectorXd xb_next = Eigen::VectorXd::Zero(np);  // xbar one sub-sample on with v
        for (int a = 0; a < np; ++a) {
          xb_next(a) = P.B(a) * v;
          for (int b = 0; b < np; ++b) xb_next(a) += P.A(a, b) * xb(b);
        }
        xb = xb_next;
      }
      for (int a = 0; a < n; ++a) {
        next(a) = p.B(a, 0) * e;
        for (int b = 0; b < n; ++b) next(a) += p.A(a, b) * x(b);
      }
      x = next;
      ++predictions;
    }
    // The plant: the design model, one sub-sample per input, with an input disturbance.
    const double d = force(rng);
    for (int i = 0; i < 2; ++i)
      xt = Eigen::MatrixXd(P.A) * xt + Eigen::VectorXd(P.B) * (out.u[i] + d);
  }
  EXPECT_EQ(predictions, 3000 * kMaxAhead);
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(largest, 0.01);
  EXPECT_LE(worst, 1e-9 * largest) << "worst " << worst << " A of " << largest << " A";
}

// With neither noise nor disturbance the design model is the plant: the estimate is exact, and each
// answer's predictions are the answers the law then gives (to 1e-9 of the largest current), both
// sub-samples.
TEST(StateSpace, OnIeejItsPredictionsAreTheAnswersOnTheDesignModel) {
  auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  auto law = make_law(example_as_state_space(ctx.plant.sample_time_s), ctx);
  const DiscreteStateSpace& P = ctx.model.discrete;
  law->reset(2.0);
  // The plant at rest at 2 tracks under its holding current (the law's reset state): x = A x + B
  // u0.
  const double u0 = 2.0 / (Eigen::RowVectorXd(P.C) *
                           (Eigen::MatrixXd::Identity(P.order(), P.order()) - Eigen::MatrixXd(P.A))
                               .lu()
                               .solve(Eigen::VectorXd(P.B)))(0);
  Vec xt = Vec((Eigen::MatrixXd::Identity(P.order(), P.order()) - Eigen::MatrixXd(P.A))
                   .lu()
                   .solve(Eigen::VectorXd(P.B) * u0));
  Vec scratch = xt;
  const auto ref = [](int k) {
    Reference r;
    r.position = k < 100 ? 2.0 : 3.0;
    return r;
  };
  std::vector<ControlOutput> answers;
  for (int k = 0; k < 1500; ++k) {
    Reference ahead[kMaxAhead];
    ControlOutput out;
    ASSERT_EQ(law->update(input_with_references_ahead(k, P.C.dot(xt), ref, ahead), out),
              UpdateStatus::ok);
    ASSERT_EQ(out.n_ahead, kMaxAhead);
    answers.push_back(out);
    for (int i = 0; i < out.n_u; ++i) P.step(xt, out.u[i], scratch);
  }
  double worst = 0.0, largest = 0.0;
  for (size_t k = 0; k + kMaxAhead < answers.size(); ++k)
    for (int h = 0; h < kMaxAhead; ++h)
      for (int i = 0; i < 2; ++i) {
        largest = std::max(largest, std::abs(answers[k + 1 + h].u[i]));
        worst = std::max(worst, std::abs(answers[k].u_ahead[h][i] - answers[k + 1 + h].u[i]));
      }
  EXPECT_GT(largest, 0.01);
  EXPECT_LE(worst, 1e-9 * largest) << "worst " << worst << " A of " << largest << " A";
}

// A controller miss of 12 and of 20 samples, longer than the plan, one sample into a 1-track step,
// none of whose positions reached the law (control_ahead_check.hpp): the plant ran every period of
// the gap, the answer's eight predictions (both sub-samples), then the last of them held. The
// design-model predictor ran the same inputs through every period, so on the design model the
// predictions sent from the gap on are the answers the law then gives, to 1e-9 of the largest
// current.
TEST(StateSpace, OnIeejAfterAMissLongerThanThePlanItsPredictionsAreTheAnswersToCome) {
  auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  const DiscreteStateSpace& P = ctx.model.discrete;
  const Eigen::MatrixXd I_minus_A =
      Eigen::MatrixXd::Identity(P.order(), P.order()) - Eigen::MatrixXd(P.A);
  const double u0 = 2.0 / (Eigen::RowVectorXd(P.C) * I_minus_A.lu().solve(Eigen::VectorXd(P.B)))(0);
  for (const int64_t gap : {12, 20}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    auto law = make_law(example_as_state_space(ctx.plant.sample_time_s), ctx);
    law->reset(2.0);
    // The plant at rest at 2 tracks under its holding current (the law's reset state).
    Vec xt = Vec(I_minus_A.lu().solve(Eigen::VectorXd(P.B) * u0));
    Vec scratch = xt;
    const auto rec = record_control_ahead_across_a_hold(
        *law, 12, gap, 1500,
        [](int k) {
          Reference r;
          r.position = k < 11 ? 2.0 : 3.0;
          return r;
        },
        [&] { return P.C.dot(xt); },
        [&](const double* u, int n_u) {
          for (int i = 0; i < n_u; ++i) P.step(xt, u[i], scratch);
        });
    EXPECT_GT(rec.largest_u, 0.01);
    EXPECT_LE(rec.worst_mismatch(), 1e-9 * rec.largest_u);
  }
}

// Its loop model (controller/loop_model) has ieej_baseline's frequency response: L(e^{jwT}) on the
// nominal plant at 40 frequencies, 10 Hz to Nyquist, to 1e-9 relative.
TEST(StateSpace, LoopModelIsIeejBaselines) {
  auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  auto baseline = make_law(Config::load_file(kExampleYaml), ctx);
  auto ss = make_law(example_as_state_space(ctx.plant.sample_time_s), ctx);
  const auto mb = linear_law_model(*baseline), ms = linear_law_model(*ss);
  ASSERT_TRUE(mb && ms);
  EXPECT_EQ(ms->substeps(), 2);
  const LiftedPlant plant = lift_plant(model->linear_model(), 2);
  const double nyquist = 0.5 / ctx.plant.sample_time_s;
  for (int i = 0; i < 40; ++i) {
    const double f = 10.0 * std::pow(nyquist * 0.999 / 10.0, i / 39.0);
    const std::complex<double> lb = open_loop(plant, *mb, f), ls = open_loop(plant, *ms, f);
    EXPECT_LE(std::abs(lb - ls), 1e-9 * std::abs(lb)) << f << " Hz";
  }
  // And one output held with the notches given as sections: the compensator alone plus notches: the
  // law.
  const Config example = Config::load_file(kExampleYaml);
  const DiscreteStateSpace k = realize(
      {example.numbers("numerator"), example.numbers("denominator")}, ctx.plant.sample_time_s);
  std::string text = "law: state_space\nTs_s: " + std::to_string(ctx.plant.sample_time_s) +
                     "\ninputs: [error]\nallow_unstable: true\n";
  text = "law: state_space\ninputs: [error]\nallow_unstable: true\n";
  char buf[64];
  std::snprintf(buf, sizeof buf, "Ts_s: %.17g\n", ctx.plant.sample_time_s);
  text += buf;
  text += "A: " + test::yaml_matrix(Eigen::MatrixXd(k.A)) +
          "\nB: " + test::yaml_matrix(Eigen::MatrixXd(Eigen::VectorXd(k.B))) +
          "\nC: " + test::yaml_matrix(Eigen::MatrixXd(Eigen::RowVectorXd(k.C))) +
          "\nD: " + test::yaml_matrix(Eigen::MatrixXd::Constant(1, 1, k.D)) + "\n";
  YAML::Node node = YAML::Load(text);
  node["notches"] = YAML::Clone(example.node()["notches"]);
  auto held = make_law(Config(node, "held.yaml", ""), ctx);
  const auto mh = linear_law_model(*held);
  ASSERT_TRUE(mh);
  for (int i = 0; i < 40; ++i) {
    const double f = 10.0 * std::pow(nyquist * 0.999 / 10.0, i / 39.0);
    const std::complex<double> lb = open_loop(plant, *mb, f), lh = open_loop(plant, *mh, f);
    EXPECT_LE(std::abs(lb - lh), 1e-9 * std::abs(lb)) << f << " Hz";
  }
}

// update() makes no heap allocation (common/rt_loop.hpp's alloc_counter), predictions included.
TEST(StateSpace, UpdateAllocatesNothing) {
  auto model = plant::make_plant_model(Config::load_file(kSkeletonPlant));
  const LawContext ctx(model->design_model());
  char text[512];
  std::snprintf(text, sizeof text,
                "law: state_space\nTs_s: %.17g\ninputs: [reference, measurement]\n"
                "A: [[0.5, 0.1], [0, 0.2]]\nB: [[1, -1], [0, 0.5]]\nC: [[2, 1]]\nD: [[3, -3]]\n"
                "notches: [{frequency_hz: 1000, depth_db: 20, width_hz: 200}]\n",
                ctx.plant.sample_time_s);
  auto law = make_law(Config::parse(text, "alloc.yaml"), ctx);
  law->reset(0.0);
  Stimulus stim;
  Reference ahead[kMaxAhead];
  ControlOutput out;
  alloc_counter::arm_this_thread();
  int predicted = 0;
  for (int k = 0; k < 1000; ++k) {
    ControlInput in = stim.next(k);
    in.ahead = ahead;
    in.ahead_count = kMaxAhead;
    (void)law->update(in, out);
    predicted += out.n_ahead;
  }
  const int64_t allocations = alloc_counter::this_thread_count();
  alloc_counter::disarm_this_thread();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(predicted, 1000 * kMaxAhead);  // the rigid body gives predictions
}

// On a plant that moves as the law's rigid-body predictor expects (the skeleton's double
// integrator, no noise), each answer's predictions are the answers the law then gives, to 1e-9 of
// the largest current (the same check as pd_lead's and the SMC family's: control_ahead_check.hpp).
TEST(StateSpace, PredictionsAreTheAnswersOnTheDesignModel) {
  auto model = plant::make_plant_model(Config::load_file(kSkeletonPlant));
  const LawContext ctx(model->design_model());
  const double T = ctx.plant.sample_time_s;
  const double K = measured_acceleration_constant(ctx.model);
  // PD on the error: x = e_{k-1}; u = kp e + kd (e - e_{k-1}) / T.
  const double kp = 0.2, kd = 0.2 * 4e-4;
  char text[512];
  std::snprintf(text, sizeof text,
                "law: state_space\nTs_s: %.17g\ninputs: [error]\nA: [[0]]\nB: [[1]]\nC: "
                "[[%.17g]]\nD: [[%.17g]]\nobserver_pole: 0\n",
                T, -kd / T, kp + kd / T);
  auto law = make_law(Config::parse(text, "pd.yaml"), ctx);
  law->reset(0.0);
  // The predictor's own model: position += T v + T^2 K u / 2, v += T K u; with observer pole 0 and
  // exact measurements it equals the plant.
  double pos = 0.0, vel = 0.0;
  const auto rec = record_control_ahead(
      *law, 600,
      [](int k) {
        Reference r;
        r.position = k < 50 ? 0.0 : 1.0;
        return r;
      },
      [&] { return pos; },
      [&](double u) {
        pos += T * vel + 0.5 * T * T * K * u;
        vel += T * K * u;
      });
  EXPECT_GT(rec.largest_u, 0.0);
  EXPECT_LE(rec.worst_mismatch(), 1e-9 * rec.largest_u);
}

// The rigid-body predictor through a controller miss of 12 and of 20 samples, longer than the plan
// (control_ahead_check.hpp): the plant (the predictor's own model) ran every period of the gap, the
// eight predictions, then the last held; the predictor ran the same, so the predictions sent from
// the gap on are the answers the law then gives, to 1e-9 of the largest current.
TEST(StateSpace, AfterAMissLongerThanThePlanThePredictionsAreTheAnswersToCome) {
  auto model = plant::make_plant_model(Config::load_file(kSkeletonPlant));
  const LawContext ctx(model->design_model());
  const double T = ctx.plant.sample_time_s;
  const double K = measured_acceleration_constant(ctx.model);
  const double kp = 0.2, kd = 0.2 * 4e-4;  // PD on the error, as above
  char text[512];
  std::snprintf(text, sizeof text,
                "law: state_space\nTs_s: %.17g\ninputs: [error]\nA: [[0]]\nB: [[1]]\nC: "
                "[[%.17g]]\nD: [[%.17g]]\nobserver_pole: 0\n",
                T, -kd / T, kp + kd / T);
  for (const int64_t gap : {12, 20}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    auto law = make_law(Config::parse(text, "pd.yaml"), ctx);
    law->reset(0.0);
    double pos = 0.0, vel = 0.0;
    const auto rec = record_control_ahead_across_a_hold(
        *law, 12, gap, 150,
        [](int k) {
          Reference r;
          r.position = k < 11 ? 0.0 : 1.0;
          return r;
        },
        [&] { return pos; },
        [&](const double* u, int) {
          pos += T * vel + 0.5 * T * T * K * u[0];
          vel += T * K * u[0];
        });
    EXPECT_GT(rec.largest_u, 0.0);
    EXPECT_LE(rec.worst_mismatch(), 1e-9 * rec.largest_u);
  }
}

std::string load_error(const std::string& body, const std::string& plant_yaml = kSkeletonPlant) {
  auto model = plant::make_plant_model(Config::load_file(plant_yaml));
  const LawContext ctx(model->design_model());
  char ts[40];
  std::snprintf(ts, sizeof ts, "%.17g", ctx.plant.sample_time_s);
  std::string text = body;
  for (size_t at; (at = text.find("$T")) != std::string::npos;) text.replace(at, 2, ts);
  try {
    make_law(Config::parse(text, "my_law.yaml"), ctx);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Each bad file is refused with the file, the line and the key, and what was expected.
TEST(StateSpace, BadFilesAreRefusedAtTheKeysLine) {
  const std::string good_head = "law: state_space\nTs_s: $T\ninputs: [error]\n";
  EXPECT_EQ(load_error(good_head + "A: [[0.5]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\n"), "");
  // B with two rows for a 1-state A.
  std::string e = load_error(good_head + "A: [[0.5]]\nB: [[1], [2]]\nC: [[1]]\nD: [[0]]\n");
  EXPECT_NE(e.find("my_law.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("B"), std::string::npos) << e;
  EXPECT_NE(e.find("1 x 1"), std::string::npos) << e;
  // D with two columns for one input.
  e = load_error(good_head + "A: [[0.5]]\nB: [[1]]\nC: [[1]]\nD: [[0, 1]]\n");
  EXPECT_NE(e.find("my_law.yaml:7"), std::string::npos) << e;
  EXPECT_NE(e.find("D"), std::string::npos) << e;
  // A not square.
  e = load_error(good_head + "A: [[0.5, 0], [0, 0.1, 2]]\nB: [[1], [1]]\nC: [[1, 1]]\nD: [[0]]\n");
  EXPECT_NE(e.find("my_law.yaml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("2 x 2"), std::string::npos) << e;
  // Three outputs on a plant with one control update per sample.
  e = load_error(good_head + "A: [[0.5]]\nB: [[1]]\nC: [[1], [1], [1]]\nD: [[0], [0], [0]]\n");
  EXPECT_NE(e.find("my_law.yaml:6"), std::string::npos) << e;
  EXPECT_NE(e.find("1 output"), std::string::npos) << e;
  // Unstable A (spectral radius 1.2), refused; taken with allow_unstable.
  e = load_error(good_head + "A: [[1.2]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\n");
  EXPECT_NE(e.find("my_law.yaml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("spectral radius"), std::string::npos) << e;
  EXPECT_NE(e.find("allow_unstable"), std::string::npos) << e;
  EXPECT_EQ(
      load_error(good_head + "allow_unstable: true\nA: [[1.2]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\n"),
      "");
  // An integrator (|z| = 1) is refused too without allow_unstable.
  e = load_error(good_head + "A: [[1]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\n");
  EXPECT_NE(e.find("spectral radius"), std::string::npos) << e;
  // Sample time not the plant's.
  e = load_error(
      "law: state_space\nTs_s: 1e-3\ninputs: [error]\nA: [[0.5]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\n");
  EXPECT_NE(e.find("my_law.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("Ts_s"), std::string::npos) << e;
  EXPECT_NE(e.find("sample time"), std::string::npos) << e;
  // NaN in C.
  e = load_error(good_head + "A: [[0.5]]\nB: [[1]]\nC: [[.nan]]\nD: [[0]]\n");
  EXPECT_NE(e.find("my_law.yaml:6"), std::string::npos) << e;
  EXPECT_NE(e.find("C"), std::string::npos) << e;
  // An unknown input signal, and a misspelt key.
  e = load_error(
      "law: state_space\nTs_s: $T\ninputs: [error, velocity]\nA: [[0.5]]\nB: [[1, 1]]\nC: "
      "[[1]]\nD: [[0, 0]]\n");
  EXPECT_NE(e.find("my_law.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("velocity"), std::string::npos) << e;
  e = load_error(good_head + "A: [[0.5]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\nallow_unstabel: true\n");
  EXPECT_NE(e.find("allow_unstabel"), std::string::npos) << e;
}

}  // namespace
}  // namespace hddservo::controller
