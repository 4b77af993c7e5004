// The across-papers table of `servo reproduce shim`: the same five seeks on vcm_emf with
// 2-DOF + Shim profile, PTOS and CNF (PTOS and CNF from config/controllers/ptos_vcm.yaml and
// cnf_vcm.yaml).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "experiments/shim_experiment.hpp"
#include "plant/model.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kRoot = HDD_SOURCE_DIR;
const std::string kScenario = kRoot + "/config/scenarios/shim_seek.yaml";

// The vcm_emf constants of config/plants/vcm_emf.yaml, typed in (Shim & Morris eq. (1) with the
// file's comments): Kt Ra / J = 951.2 m/(s^2 A), 1e5 tpi, Rc + Rs = 6.5 ohm, Ke = 0.04756 V s/rad,
// L = 0.6 mH, Ra = 0.05 m.
constexpr double kAccelPerAmp = 951.2 * (1e5 / 0.0254);  // [track/(s^2 A)]
constexpr double kResistance = 6.5;                      // [ohm]
constexpr double kBackEmf = 0.04756;                     // [V s/rad]
constexpr double kArm = 0.05;                            // [m]
constexpr double kCoilTau = 6.0e-4 / 6.5;                // L / R [s]
constexpr double kTrackPerM = 1e5 / 0.0254;

// `servo reproduce shim --scenario FILE` (tools/reproduce_shim_main.cpp): a scenario it cannot run
// -- missing, a directory, or not a Shim & Morris seek scenario -- and an unknown option are
// refused with exit 2, the file and what was expected named on stderr, and no output folder made.
TEST(ShimExperiment, TheToolRefusesWhatItCannotRunWithExitTwoAndWritesNothing) {
  namespace fs = std::filesystem;
  const std::string tool = std::string(HDD_BINARY_DIR) + "/tools/hddservo_reproduce_shim";
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("shim_refusals_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "a_folder.yaml");
  const fs::path out = dir / "out", err = dir / "stderr.txt";
  auto refusal = [&](const std::string& args) {
    const int rc = std::system((tool + " --no-scan --out " + out.string() + " " + args + " 2>" +
                                err.string() + " >/dev/null")
                                   .c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    return std::make_pair(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text.str());
  };
  const std::string missing = (dir / "missing.yaml").string(),
                    folder = (dir / "a_folder.yaml").string();
  const std::string demo = kRoot + "/config/scenarios/demo.yaml";
  for (const auto& [args, expected] : std::vector<std::pair<std::string, std::string>>{
           {"--scenario " + missing,
            missing + ": cannot open the file (No such file or directory)"},
           {"--scenario " + folder, folder + ": a directory, expected a regular YAML file"},
           {"--scenario " + demo, demo + ": refgen.profile: expected shim"},
           {"--no-such-option", "--no-such-option"}}) {
    const auto [status, text] = refusal(args);
    EXPECT_EQ(status, 2) << args << ": " << text;
    EXPECT_NE(text.find(expected), std::string::npos) << args << ": " << text;
    EXPECT_FALSE(fs::exists(out)) << args << ": the output folder was made";
  }
  fs::remove_all(dir);
}

TEST(ShimExperiment, AcrossPapersEveryLawSettlesEverySeekWithinTheBand) {
  // Bound: overshoot <= the scenario's settle band (0.1 track). It is the scan's admissibility
  // condition for PTOS and CNF (a seek that overshoots past the band has to come back into it,
  // which is what the settling time is meant to exclude), and the 2-DOF law tracks a profile that
  // ends at rest on the target.
  const std::string out = ::testing::TempDir() + "/shim_across";
  std::ostringstream log;
  const nlohmann::json j = run_shim_experiment(kScenario, out, log, /*with_scan=*/false);
  ASSERT_TRUE(j.contains("across_papers")) << log.str();
  const nlohmann::json& a = j.at("across_papers");
  const double band = a.at("settle_band_track").get<double>();
  EXPECT_DOUBLE_EQ(band, 0.1);
  const nlohmann::json& rows = a.at("rows");
  ASSERT_EQ(rows.size(), 3u);
  const std::vector<std::string> laws = {"two_dof+shim", "ptos", "cnf"};
  const std::vector<double> lengths = {1, 10, 100, 1000, 10000};
  for (size_t r = 0; r < rows.size(); ++r) {
    EXPECT_EQ(rows[r].at("law").get<std::string>(), laws[r]);
    ASSERT_TRUE(rows[r].at("seeks").is_array()) << laws[r] << ": " << rows[r].dump();
    const nlohmann::json& seeks = rows[r].at("seeks");
    ASSERT_EQ(seeks.size(), lengths.size()) << laws[r];
    for (size_t i = 0; i < seeks.size(); ++i) {
      const nlohmann::json& s = seeks[i];
      EXPECT_DOUBLE_EQ(s.at("seek_tracks").get<double>(), lengths[i]);
      ASSERT_TRUE(s.at("settling_time_s").is_number()) << laws[r] << " " << lengths[i];
      ASSERT_TRUE(s.at("overshoot_track").is_number()) << laws[r] << " " << lengths[i];
      EXPECT_TRUE(s.at("settled").get<bool>()) << laws[r] << " " << lengths[i] << " tracks";
      EXPECT_GT(s.at("settling_time_s").get<double>(), 0.0) << laws[r] << " " << lengths[i];
      EXPECT_LE(s.at("overshoot_track").get<double>(), band)
          << laws[r] << " " << lengths[i] << " tracks";
      EXPECT_LE(s.at("peak_abs_u").get<double>(), 12.0) << laws[r] << " " << lengths[i];
      // No law gets the head into the band sooner than it physically can: from rest, with the coil
      // current i <= 12 V / R while the head accelerates (L di/dt = u - R i - Ke w, w >= 0), even
      // with unlimited braking: sqrt(2 (D - band) / a).
      EXPECT_GE(s.at("settling_time_s").get<double>(),
                std::sqrt(2.0 * (lengths[i] - band) / (kAccelPerAmp * 12.0 / kResistance)))
          << laws[r] << " " << lengths[i];
    }
  }
  // The same profile structure on ieej_v1 (config/scenarios/shim_seek_ieej.yaml): every seek
  // settles inside the band and within the 1 A amplifier limit.
  ASSERT_TRUE(j.contains("closed_loop_ieej")) << log.str();
  const nlohmann::json& ieej = j.at("closed_loop_ieej").at("seeks");
  ASSERT_EQ(ieej.size(), lengths.size());
  for (size_t i = 0; i < ieej.size(); ++i) {
    EXPECT_DOUBLE_EQ(ieej[i].at("seek_tracks").get<double>(), lengths[i]);
    EXPECT_TRUE(ieej[i].at("settled").get<bool>()) << lengths[i];
    EXPECT_LE(ieej[i].at("overshoot_track").get<double>(), 0.1) << lengths[i];
    EXPECT_LE(ieej[i].at("peak_abs_u").get<double>(), 1.0) << lengths[i];
    EXPECT_EQ(ieej[i].at("input_unit").get<std::string>(), "A");
  }
}

TEST(ShimExperiment, SeekTableMeetsTheClosedFormBoundsAndEndsAtRestOnTheTarget) {
  // Every row of the seek table (the time-optimal plan without intermediate levels) against bounds
  // that do not use the planner:
  //  - the stage order of eqs. (4), (7): 0 < k_cv < k_sw < k_settle < k_f;
  //  - |u| <= the feed-forward supply (11 V) on every level;
  //  - its voltage sequence, rebuilt here from the stage definitions and driven through the plant
  //    model (the emulator's exact ZOH of vcm_emf, not the planner's table), ends on the target at
  //    rest within the planner's final tolerances (0.05 track, 50 track/s, 0.01 A), with the final
  //    errors the table reports (1e-6 track, 1e-3 track/s, 1e-6 A: two discretizations of one
  //    model);
  //  - the coil current stays within (V + Ke w_max) / R, w_max = v_lim / Ra (L di/dt = u - R i - Ke
  //  w);
  //  - k_f T is no shorter than the bang-bang time 2 sqrt(D / a_max) with a_max = (Kt Ra / J) ky
  //  i_max
  //    nor than D / v_lim (rigorous lower bounds), and no longer than a trapezoid at the weakest
  //    acceleration a_min = (Kt Ra / J) ky (V - Ke w_max) / R, top speed min(0.95 v_lim, sqrt(a_min
  //    D)), plus 4 coil time constants of current lag (0 -> +i, +i -> -i, -i -> 0) and one sample
  //    per switch rounded up (a model, not a proof; measured margins 0.23 samples at 1000 tracks,
  //    0.9 to 7.5 samples at the others);
  //  - the long seeks (1000, 10000 tracks) reach the saturated current (V - Ke w_max) / R.
  const std::string out = ::testing::TempDir() + "/shim_table";
  std::ostringstream log;
  const nlohmann::json j = run_shim_experiment(kScenario, out, log, /*with_scan=*/false);
  const double Ts = j.at("limits").at("sample_time_s").get<double>();
  const double V = j.at("limits").at("voltage_limit_v").get<double>();
  const double v_lim = j.at("limits").at("velocity_limit_track_per_s").get<double>();
  ASSERT_DOUBLE_EQ(V, 11.0);
  ASSERT_DOUBLE_EQ(v_lim, 5.9055e6);
  const double w_max = v_lim / kTrackPerM / kArm;  // [rad/s]
  const double i_max = (V + kBackEmf * w_max) / kResistance, a_max = kAccelPerAmp * i_max;
  const double a_min = kAccelPerAmp * (V - kBackEmf * w_max) / kResistance;
  const std::vector<double> lengths = {1, 10, 100, 1000, 10000};
  const nlohmann::json& rows = j.at("rows");
  ASSERT_EQ(rows.size(), lengths.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    const nlohmann::json& row = rows[r];
    const double D = lengths[r];
    ASSERT_DOUBLE_EQ(row.at("seek_tracks").get<double>(), D);
    const int stages = row.at("stages").get<int>(), k_cv = row.at("k_cv").get<int>(),
              k_sw = row.at("k_sw").get<int>(), k_settle = row.at("k_settle").get<int>(),
              kf = row.at("kf").get<int>();
    const double umax = row.at("umax_v").get<double>(), umin = row.at("umin_v").get<double>(),
                 ucv = row.at("ucv_v").get<double>();
    // Four stages below the velocity limit, five (with coasting) at 10000 tracks.
    EXPECT_EQ(stages, D < 10000 ? 4 : 5) << D;
    const int accel_end = stages == 5 ? k_cv : k_sw;
    EXPECT_GT(accel_end, 0) << D;
    if (stages == 5) {
      EXPECT_GT(k_sw, k_cv) << D;
    }
    EXPECT_GT(k_settle, k_sw) << D;
    EXPECT_GT(kf, k_settle) << D;
    EXPECT_LE(std::abs(umax), V) << D;
    EXPECT_LE(std::abs(umin), V) << D;
    EXPECT_GT(umax, 0.0) << D;
    EXPECT_LT(umin, 0.0) << D;
    // The coasting voltage holds v_cv = 0.95 v_lim at zero current: Ke w / Ra-free form Ke v / (ky
    // Ra).
    if (stages == 5) {
      EXPECT_NEAR(ucv, kBackEmf * 0.95 * v_lim / kTrackPerM / kArm, 1e-6) << D;
    }

    // The plan through the plant model, from rest at 0.
    auto model = plant::make_plant_model(Config::load_file(kRoot + "/config/plants/vcm_emf.yaml"));
    ASSERT_DOUBLE_EQ(model->info().sample_time_s, Ts);
    model->reset(0.0);
    double peak_current = 0.0, peak_velocity = 0.0;
    for (int k = 0; k < kf; ++k) {
      const double u = k < accel_end ? umax : k < k_sw ? ucv : k < k_settle ? umin : 0.0;
      const double d = 0.0;
      model->advance(&u, &d, 1);
      peak_current = std::max(peak_current, std::abs(model->current()));
      peak_velocity = std::max(peak_velocity, std::abs(model->velocity()));
    }
    EXPECT_NEAR(model->position(), D, 0.05) << D;
    EXPECT_NEAR(model->velocity(), 0.0, 50.0) << D;
    EXPECT_NEAR(model->current(), 0.0, 0.01) << D;
    EXPECT_NEAR(model->position() - D, row.at("final_pos_err_track").get<double>(), 1e-6) << D;
    EXPECT_NEAR(model->velocity(), row.at("final_vel_err").get<double>(), 1e-3) << D;
    EXPECT_NEAR(model->current(), row.at("final_cur_err_a").get<double>(), 1e-6) << D;
    EXPECT_LE(peak_current, i_max) << D;
    EXPECT_LE(peak_velocity, v_lim) << D;

    const double t = kf * Ts;
    EXPECT_GE(t, 2.0 * std::sqrt(D / a_max)) << D;
    EXPECT_GE(t, D / v_lim) << D;
    const double v_top = std::min(0.95 * v_lim, std::sqrt(a_min * D));
    const double trapezoid = D / v_top + v_top / a_min;
    EXPECT_LE(t, trapezoid + 4.0 * kCoilTau + 3.0 * Ts) << D;
    // The long seeks drive the coil into saturation: the accelerating current reaches (V - Ke
    // w_max) / R.
    if (D >= 1000) {
      EXPECT_GE(peak_current, (V - kBackEmf * w_max) / kResistance) << D;
    }
  }
  // The 2-DOF loop tracking these plans (closed_loop): every seek settles no earlier than a head
  // can physically get into the band (from rest with i <= V / R while accelerating: sqrt(2 (D -
  // band) / a)), and no later than the plan's end plus 1 ms.
  const nlohmann::json& cl = j.at("closed_loop").at("seeks");
  ASSERT_EQ(cl.size(), lengths.size());
  const double band = j.at("closed_loop").at("settle_band_track").get<double>();
  for (size_t i = 0; i < cl.size(); ++i) {
    const double D = lengths[i];
    const double ts = cl[i].at("settling_time_s").get<double>();
    EXPECT_TRUE(cl[i].at("settled").get<bool>()) << D;
    EXPECT_GE(ts, std::sqrt(2.0 * (D - band) / (kAccelPerAmp * 12.0 / kResistance))) << D;
    EXPECT_LE(ts, rows[i].at("seek_time_s").get<double>() + 1e-3) << D;
  }
}

TEST(ShimExperiment, AccelerationConstantOfTheConfigsIsVcmEmfsRestValue) {
  // a = (Kt Ra / J) ky / (Rc + Rs) [track/(s^2 V)]: the current per volt at rest (i = u / R) times
  // the acceleration per ampere, in tracks (ky = tpi / 0.0254 track/m).
  const Config p = Config::load_file(kRoot + "/config/plants/vcm_emf.yaml");
  const double a = p.number("torque_constant_nm_per_a") * p.number("arm_length_m") /
                   p.number("inertia_kg_m2") * (p.number("tpi") / 0.0254) /
                   (p.number("coil_resistance_ohm") + p.number("sense_resistance_ohm"));
  for (const std::string name : {"ptos", "cnf"}) {
    const Config law = Config::load_file(kRoot + "/config/controllers/" + name + "_vcm.yaml");
    EXPECT_NEAR(law.number("acceleration_constant") / a, 1.0, 1e-9) << name;
    EXPECT_DOUBLE_EQ(law.number("u_max"), p.number("input_limit")) << name;
  }
}

TEST(ShimExperiment, DesignRuleOnKnownScores) {
  const double Ts = 1e-4;
  monitor::SeekMetrics ok{1e-3, true, 0.05, 1.0}, slow{2e-3, true, 0.0, 1.0};
  const AcrossScore s = score_across({ok, slow});
  EXPECT_TRUE(s.all_settled);
  EXPECT_DOUBLE_EQ(s.worst_settle_s, 2e-3);
  EXPECT_DOUBLE_EQ(s.mean_settle_s, 1.5e-3);
  EXPECT_DOUBLE_EQ(s.max_overshoot, 0.05);
  EXPECT_TRUE(across_admissible(s, 0.1));
  EXPECT_FALSE(across_admissible(s, 0.04));  // overshoot past the band
  monitor::SeekMetrics never = ok;
  never.settled = false;
  EXPECT_FALSE(across_admissible(score_across({ok, never}), 0.1));
  EXPECT_FALSE(across_admissible(score_across({}), 0.1));
  // Worst settling time first; within half a sample the mean decides.
  AcrossScore a = s, b = s;
  b.worst_settle_s += Ts;
  EXPECT_TRUE(across_better(a, b, Ts));
  EXPECT_FALSE(across_better(b, a, Ts));
  b.worst_settle_s = a.worst_settle_s + 0.4 * Ts;
  b.mean_settle_s = a.mean_settle_s - 1e-4;
  EXPECT_TRUE(across_better(b, a, Ts));
  EXPECT_FALSE(across_better(a, b, Ts));
}

}  // namespace
}  // namespace hddservo::experiments
