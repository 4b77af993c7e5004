// Every law is invariant under a shift of the track: stepped from a head at rest at track c with
// the measurements and references shifted by c, it gives the same outputs (u_k, its sub-samples,
// its control-ahead predictions, mode and saturation) as from track 0. A law that used an absolute
// position where it means an error (a state reset to 0 instead of to the start track, a prediction
// built from y instead of r - y) differs here by the offset times a gain. Checked at c = 1000 and
// at a negative track, for each law as configured in config/controllers on the plant it is designed
// for. The one exception is by design and checked as such: a law that holds the head against the
// plant's pivot stiffness adds the holding current c / P(0) at track c (P(0): the plant's DC gain,
// computed here from its modal form), through its notch chain's DC gain N(1).
//
// Tolerance: the shifted inputs carry a rounding error of an ulp of c (about 1e-13 c); the laws
// turn an error into u with gains up to about 1 / (K T^2) per output unit and differentiate it over
// one sample, so u may differ by about 1e-13 |c| / |e| relative to its size: with |c| <= 5000 and
// errors of about a track, below 1e-8 of the largest |u|. A shift-dependence bug gives a difference
// of order 1.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "controller/law.hpp"
#include "controller/notch.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {
namespace {

struct LawOnPlant {
  std::string law, plant;
  bool seek_mode = false;  // the plant's seek-mode model (two_dof_ieej is designed on it)
  // The law holds the head against the plant's stiffness: at track c it adds the holding current
  // c / P(0) (ieej_baseline's reset, for a plant with a pivot spring).
  bool holds_position = false;
};

const std::vector<LawOnPlant> kLaws{
    {"pd_lead_skeleton", "skeleton_double_integrator"},
    {"ieej_baseline", "ieej_v1", false, true},
    {"ieej_baseline_tustin", "ieej_v1", false, true},
    {"ieej_baseline", "ieej_v2", false, true},
    {"smc", "ieej_v1"},
    {"fssmc", "ieej_v1"},
    {"fssmc_adaptive", "ieej_v1"},
    {"two_dof_ieej", "ieej_v1", true},
    {"two_dof_ieej_live", "ieej_v1", true},
    {"two_dof_vcm", "vcm_emf"},
    {"ptos", "cnf_st31276a"},
    {"ptos_vcm", "vcm_emf"},
    {"cnf", "cnf_st31276a"},
    {"cnf_scheduled", "cnf_st31276a"},
    {"cnf_vcm", "vcm_emf"},
};

std::string path(const std::string& dir, const std::string& name) {
  return std::string(HDD_SOURCE_DIR) + "/config/" + dir + "/" + name + ".yaml";
}

// The references of a short run: track following at the start track, then a 3-unit step at k = 40
// (a seek's last stretch, with the target and a feed-forward kick), then following the new track.
Reference reference_at(int k, double c) {
  Reference r;
  const bool moved = k >= 40;
  r.position = c + (moved ? 3.0 : 0.0);
  r.target = r.position;
  r.seek_id = moved ? 1 : 0;
  r.seeking = k >= 40 && k < 45;
  r.feedforward = k == 40 ? 1e-3 : 0.0;
  return r;
}

// Measurements: the head near the reference with a few tenths of a unit of error, not a closed loop
// (the law's outputs are compared, not its loop).
double measured_at(int k, double c) {
  const double moved = k >= 45 ? 3.0 - 3.0 * std::exp(-0.2 * (k - 45)) : 0.0;
  return c + moved + 0.2 * std::sin(0.37 * k) + 0.05 * std::cos(1.9 * k);
}

std::vector<ControlOutput> run(ControlLaw& law, double c, int samples) {
  law.reset(c);
  std::vector<ControlOutput> outs;
  std::vector<Reference> refs(static_cast<size_t>(samples + kMaxAhead + 1));
  for (int k = 0; k < static_cast<int>(refs.size()); ++k)
    refs[static_cast<size_t>(k)] = reference_at(k, c);
  for (int k = 0; k < samples; ++k) {
    ControlInput in;
    in.seq = k;
    in.measured = measured_at(k, c);
    in.reference = refs[static_cast<size_t>(k)];
    in.ahead = &refs[static_cast<size_t>(k + 1)];
    in.ahead_count = kMaxAhead;
    ControlOutput out;
    const UpdateStatus status = law.update(in, out);
    EXPECT_EQ(status, UpdateStatus::ok) << law.name() << " at track " << c << ", k " << k;
    outs.push_back(out);
  }
  return outs;
}

TEST(LawOffset, EveryLawFromANonZeroTrackEqualsTheSameLawFromZeroShifted) {
  for (const LawOnPlant& lp : kLaws) {
    SCOPED_TRACE(lp.law + " on " + lp.plant);
    YAML::Node plant_yaml = YAML::Clone(Config::load_file(path("plants", lp.plant)).node());
    if (lp.seek_mode) plant_yaml["seek_mode"] = true;
    auto model = plant::make_plant_model(Config(plant_yaml, lp.plant + ".yaml", ""));
    // Holding current per track, 1 / P(0), from the benchmark's modal form as its YAML gives it
    // (the law computes it from the discrete sub-sample model):
    //   P(0) = Kp sum_i k_i / w_i^2,  Kp = loop_gain (Kf / m) / Tp,  w_i = 2 pi F_i.
    double holding_per_unit = 0.0;
    if (lp.holds_position) {
      const double kp =
          plant_yaml["loop_gain"].as<double>() * plant_yaml["force_constant_n_per_a"].as<double>() /
          plant_yaml["mass_kg"].as<double>() / plant_yaml["track_pitch_m"].as<double>();
      double dc = 0.0;
      for (const auto& mode : plant_yaml["modes"]) {
        const double w = 2.0 * std::numbers::pi * mode["frequency_hz"].as<double>();
        dc += kp * mode["gain"].as<double>() / (w * w);
      }
      // The law's notch chain has a DC gain N(1): exactly 1 for designed (Tustin) sections, 1
      // - 5.7e-5 for the benchmark's given sections (ieej_baseline.yaml). reset() rests the
      // compensator at u_h / N(1), so what reaches the plant is its holding current u_h = c / P(0)
      // itself, whatever N(1).
      const Config law_yaml = Config::load_file(path("controllers", lp.law));
      const double T = model->info().sample_time_s;
      const int n_u = model->info().control_substeps;
      const double notch_dc =
          NotchChain(load_notch_list(law_yaml, T, n_u), T / n_u).response(0.0).real();
      EXPECT_NEAR(notch_dc, 1.0, 1e-4);
      holding_per_unit = 1.0 / dc;
    }
    const LawContext ctx(model->design_model());
    const Config law_config = Config::load_file(path("controllers", lp.law));
    auto from_zero = make_law(law_config, ctx);
    const std::vector<ControlOutput> base = run(*from_zero, 0.0, 120);
    double scale = 0.0;
    for (const ControlOutput& o : base)
      for (int i = 0; i < o.n_u; ++i) scale = std::max(scale, std::abs(o.u[i]));
    ASSERT_GT(scale, 0.0) << "the run must make the law work";
    for (const double c : {1000.0, -5000.0}) {
      auto shifted_law = make_law(law_config, ctx);
      const std::vector<ControlOutput> shifted = run(*shifted_law, c, 120);
      const double tol = 1e-8 * scale, hold = holding_per_unit * c;
      if (lp.holds_position) {
        EXPECT_GT(std::abs(hold), 1e3 * tol) << "the holding current must be visible";
      }
      double worst = 0.0;
      int worst_k = -1;
      for (size_t k = 0; k < base.size(); ++k) {
        const ControlOutput &a = base[k], &b = shifted[k];
        ASSERT_EQ(a.n_u, b.n_u);
        ASSERT_EQ(a.n_ahead, b.n_ahead) << c << " k " << k;
        EXPECT_EQ(a.mode, b.mode) << c << " k " << k;
        EXPECT_EQ(a.saturated, b.saturated) << c << " k " << k;
        for (int i = 0; i < a.n_u; ++i) {
          const double d = std::abs(a.u[i] + hold - b.u[i]);
          if (d > worst) worst = d, worst_k = static_cast<int>(k);
          for (int j = 0; j < a.n_ahead; ++j) {
            const double dj = std::abs(a.u_ahead[j][i] + hold - b.u_ahead[j][i]);
            if (dj > worst) worst = dj, worst_k = static_cast<int>(k);
          }
        }
      }
      EXPECT_LE(worst, tol) << "track " << c << ": worst |du| " << worst << " at k " << worst_k
                            << " (largest |u| " << scale << ")";
    }
  }
}

}  // namespace
}  // namespace hddservo::controller
