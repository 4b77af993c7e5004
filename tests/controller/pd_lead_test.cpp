// The skeleton's PD-lead law on the skeleton double integrator: its recursion, and its
// control-ahead predictions (pd_lead.hpp).
#include "controller/pd_lead.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "control_ahead_check.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {
namespace {

const std::string kPlant =
    std::string(HDD_SOURCE_DIR) + "/config/plants/skeleton_double_integrator.yaml";
const std::string kLaw = std::string(HDD_SOURCE_DIR) + "/config/controllers/pd_lead_skeleton.yaml";

std::unique_ptr<PdLeadLaw> make(const plant::PlantModel& m) {
  LawContext ctx(m.design_model());
  return std::make_unique<PdLeadLaw>(load_pd_lead(Config::load_file(kLaw), ctx));
}

// A step the loop must work to follow: 2 tracks at k = 10, with a feed-forward kick.
Reference step_reference(int k) {
  Reference r;
  r.position = k < 10 ? 500.0 : 502.0;
  r.feedforward = k == 10 ? 0.01 : 0.0;
  return r;
}

// The design gives kp = wc^2 / K, kd = 2 zeta wc / K (300 Hz, zeta 0.8, K = 3.7449e9 track/(s^2
// A)), and the predictor's acceleration constant, measured on the plant's model, is kv ky = 951.2
// * 3.937e6.
TEST(PdLead, GainsFromTheDesignAndPredictorFromThePlant) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  const auto law = make(*m);
  const auto& p = law->params();
  const double wc = 2.0 * std::numbers::pi * 300.0;
  EXPECT_NEAR(p.kp, wc * wc / 3.7449e9, 1e-12 * p.kp);
  EXPECT_NEAR(p.kd, 2.0 * 0.8 * wc / 3.7449e9, 1e-12 * p.kd);
  EXPECT_NEAR(p.prediction_acceleration_constant, 951.2 * 3.937e6, 1e-6 * 951.2 * 3.937e6);
}

// u_k follows the recursion of pd_lead.hpp, computed here independently from the measurements fed
// in: u = u_ff + kp e + kd d, d_k = a d_{k-1} + (1 - a)(e_k - e_{k-1}) / T, a = exp(-2 pi 1500 Hz
// T).
TEST(PdLead, OutputIsThePdRecursion) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  const auto p = law->params();
  const double T = p.sample_time_s, a = std::exp(-2.0 * std::numbers::pi * 1500.0 * T);
  law->reset(500.0);
  double d = 0.0, prev = 0.0;
  ControlOutput out;
  for (int k = 0; k < 50; ++k) {
    ControlInput in;
    in.seq = k;
    in.measured = 500.0 + 0.3 * std::sin(0.7 * k);
    in.reference = step_reference(k);
    ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
    const double e = in.reference.position - in.measured;
    d = a * d + (1.0 - a) * (k == 0 ? 0.0 : (e - prev) / T);
    prev = e;
    EXPECT_NEAR(out.u[0], in.reference.feedforward + p.kp * e + p.kd * d, 1e-12) << "k = " << k;
  }
}

// Control-ahead: with an exact model, exact start and no noise every measurement equals the
// predictor's estimate, so the predictions u_ahead[h] sent with u_k are the controls u_{k+1+h} the
// law then computes, h = 0..7, given the references ahead. To 1e-8 A against controls up to 0.01 A:
// the predictor's acceleration constant is measured on the plant's response (plant_design.hpp),
// 5e-8 off kv ky here, which shows at the 1e-9 A level.
TEST(PdLead, ControlAheadPredictionsAreTheNextControlsWhenMeasurementsAreAsPredicted) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  m->reset(500.0);
  law->reset(500.0);
  const double d[1] = {0.0};
  const ControlAheadRecord rec = record_control_ahead(
      *law, 300, step_reference, [&] { return m->position(); },
      [&](double u) {
        const double uu[1] = {u};
        m->advance(uu, d, 1);
      });
  EXPECT_GT(rec.largest_u, 0.005);
  EXPECT_LT(rec.worst_mismatch(), 1e-8);
}

// A controller that stops answering for 8 samples right after the step: over the outage the head
// driven by the 8 predictions stays within 3e-6 track of the loop that never missed (the measured
// acceleration constant again, as above); holding u_k instead leaves it more than 0.05 track off
// (the loop is mid-transient, u changes by a lot each sample). After the outage the law's predictor
// was run on with what the plant applied, so its next predictions are as exact as before it (1e-8
// A).
TEST(PdLead, PredictionsBridgeAnEightSampleOutageWhereHoldingDoesNot) {
  auto run = [](int outage_at, bool use_predictions) {
    auto m = plant::make_plant_model(Config::load_file(kPlant));
    auto law = make(*m);
    m->reset(500.0);
    law->reset(500.0);
    ControlOutput out, last;
    const double d[1] = {0.0};
    struct Run {
      std::vector<double> positions;
      double prediction_error_after =
          0.0;  // |u_ahead[0] of answer k - u of answer k + 1|, after the outage
    } result;
    int since = 0;
    bool answered = false;
    for (int k = 0; k < 60; ++k) {
      const bool missed = outage_at >= 0 && k > outage_at && k <= outage_at + kMaxAhead;
      double u;
      if (!missed) {
        Reference ahead[kMaxAhead];
        ControlInput in = input_with_references_ahead(k, m->position(), step_reference, ahead);
        in.skipped = since;
        EXPECT_EQ(law->update(in, out), UpdateStatus::ok);
        if (answered && since == 0 && outage_at >= 0 && k > outage_at + kMaxAhead + 1)
          result.prediction_error_after =
              std::max(result.prediction_error_after, std::abs(last.u_ahead[0][0] - out.u[0]));
        last = out;
        answered = true;
        since = 0;
        u = out.u[0];
      } else {
        ++since;
        u = use_predictions ? last.u_ahead[since - 1][0] : last.u[0];
      }
      const double uu[1] = {u};
      m->advance(uu, d, 1);
      result.positions.push_back(m->position());
    }
    return result;
  };
  constexpr int kOutageAt = 11;
  const auto reference = run(-1, true), bridged = run(kOutageAt, true),
             held = run(kOutageAt, false);
  double bridged_off = 0.0, held_off = 0.0;
  for (size_t k = 0; k <= kOutageAt + kMaxAhead; ++k) {
    bridged_off = std::max(bridged_off, std::abs(bridged.positions[k] - reference.positions[k]));
    held_off = std::max(held_off, std::abs(held.positions[k] - reference.positions[k]));
  }
  EXPECT_LT(bridged_off, 3e-6);
  EXPECT_GT(held_off, 0.05);
  EXPECT_LT(bridged.prediction_error_after, 1e-8);
}

// A controller miss of 12 and of 20 samples, longer than the plan, two samples into a seek of
// 60,000 tracks from 500, the amplifier saturated throughout, none of whose positions reached the
// controller: the plant ran every period of the gap, the answer's eight predictions, then the last
// one held (control_ahead_check.hpp). The predictions sent from then on are the controls the law
// then computes on the plant (its design model, which saturates at 0.5 A), clamped to the limit, to
// 1e-6 A (the predictor's acceleration constant is measured on the plant's response, 5e-8 off
// kv ky, and a 60,000-track seek shows it): the predictor was run through every period the plant
// ran with what it applied, and every prediction is within the amplifier's limit.
TEST(PdLead, AfterAMissLongerThanThePlanThePredictionsAreTheControlsToCome) {
  for (const int64_t gap : {12, 20}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    auto m = plant::make_plant_model(Config::load_file(kPlant));
    auto law = make(*m);
    const double limit = m->info().input_limit;
    ASSERT_EQ(limit, 0.5);
    m->reset(500.0);
    law->reset(500.0);
    const double d[1] = {0.0};
    auto seek = [](int k) {
      Reference r;
      r.position = k < 10 ? 500.0 : 60500.0;
      return r;
    };
    const ControlAheadRecord rec = record_control_ahead_across_a_hold(
        *law, 12, gap, 600, seek, [&] { return m->position(); },
        [&](const double* u, int) {
          const double uu[1] = {std::clamp(u[0], -limit, limit)};
          m->advance(uu, d, 1);
        });
    EXPECT_GT(rec.largest_u, limit) << "the seek must saturate the amplifier";
    EXPECT_LT(rec.worst_mismatch_with_the_applied(limit), 1e-6);
    EXPECT_NEAR(m->position(), 60500.0, 1.0) << "and the loop arrived";
  }
}

// The controller fuzz target's case: a reference and a measurement 1e308 apart overflow
// the error. The law must not hand on a non-finite input: u = 0, no predictions, `diverged`; and
// its state must not keep the overflow: the next ordinary sample gives the recursion's answer from
// a fresh start.
TEST(PdLead, AnOverflowingErrorGivesZeroAndDivergedAndTheLawRecovers) {
  auto m = plant::make_plant_model(Config::load_file(kPlant));
  auto law = make(*m);
  const auto p = law->params();
  law->reset(0.0);
  ControlOutput out;
  ControlInput in;
  in.seq = 0;
  in.measured = -1e308;
  in.reference.position = 1e308;
  EXPECT_EQ(law->update(in, out), UpdateStatus::diverged);
  EXPECT_EQ(out.u[0], 0.0);
  EXPECT_EQ(out.n_ahead, 0);
  in.seq = 1;
  in.measured = 500.0;
  in.reference.position = 501.0;
  ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
  EXPECT_NEAR(out.u[0], p.kp * 1.0, 1e-15) << "a first sample: no derivative yet";
  for (int h = 0; h < out.n_ahead; ++h) EXPECT_TRUE(std::isfinite(out.u_ahead[h][0])) << h;
}

// The saturation flag says |u| > the amplifier's limit: on the skeleton plant (0.5 A) exactly when
// |u| exceeds 0.5, on the double integrator without an input_limit never, however large u is.
TEST(PdLead, SaturatedMeansBeyondTheAmplifiersLimitAndNeverWithoutOne) {
  for (const std::string& plant_file :
       {kPlant, std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml"}) {
    auto m = plant::make_plant_model(Config::load_file(plant_file));
    const double limit = m->info().input_limit;
    auto law = make(*m);
    law->reset(0.0);
    int saturated = 0;
    for (int k = 0; k < 40; ++k) {
      ControlInput in;
      in.seq = k;
      in.measured = 0.0;
      in.reference.position =
          k < 20 ? 0.05 * k
                 : -2000.0;  // from small errors to one past the limit (kp 9.5e-4 A/track)
      ControlOutput out;
      ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
      EXPECT_EQ(out.saturated, limit > 0.0 && std::abs(out.u[0]) > limit)
          << plant_file << " k " << k << " u " << out.u[0];
      saturated += out.saturated ? 1 : 0;
    }
    if (limit > 0.0) {
      EXPECT_GT(saturated, 0) << "the run must reach the limit";
    }
  }
}

}  // namespace
}  // namespace hddservo::controller
