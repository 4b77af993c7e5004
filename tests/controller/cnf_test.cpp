// CNF (Venkataramanan et al. 2003, eqs. (7)-(26), (38)-(44)): design math, the printed gains, the
// law.
#include <gtest/gtest.h>

#include <cmath>

#include "common/discretize.hpp"
#include "controller/cnf.hpp"
#include "plant/emulator.hpp"
#include "plant/linear_model.hpp"

namespace hddservo::controller {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

std::unique_ptr<plant::PlantModel> load_plant(const std::string& name) {
  return plant::make_plant_model(Config::load_file(kRoot + "/config/plants/" + name + ".yaml"));
}

CnfDesignModel paper_model() { return rigid_body_design_model(6.4013e7, 1e-4, 3.0); }

TEST(Cnf, DesignModelIsEq40AndEqualsThePlantsZoh) {
  // Eq. (40): A = [1 1e-4; 0 1], B = [0.3201; 6401.3] (printed to 4-5 digits).
  const CnfDesignModel m = paper_model();
  EXPECT_NEAR(m.B(0), 0.3201, 5e-5);
  EXPECT_NEAR(m.B(1), 6401.3, 1e-9);
  // The cnf_rigid plant's exact ZOH discretization is the same model (1e-9 relative).
  const DiscreteStateSpace d = load_plant("cnf_rigid")->linear_model();
  ASSERT_EQ(d.order(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(d.B(i) / m.B(i), 1.0, 1e-9);
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(d.A(i, j), m.A(i, j), 1e-12);
  }
}

TEST(Cnf, PlantModelIsEq4) {
  // cnf_st31276a's continuous model against eq. (4) as printed, G(s) = 6.4013 x 2.467e15 / (s^2
  // (s^2 + 2.513e3 s + 2.467e8)), at 20 frequencies from 10 Hz to Nyquist (5 kHz): 1e-9 relative.
  auto model = load_plant("cnf_st31276a");
  const auto* linear = dynamic_cast<const plant::LinearPlantModel*>(model.get());
  ASSERT_NE(linear, nullptr);
  EXPECT_EQ(model->info().input_unit, "V");
  EXPECT_EQ(model->info().output_unit, "um");
  EXPECT_DOUBLE_EQ(model->info().input_limit, 3.0);
  EXPECT_DOUBLE_EQ(model->info().sample_time_s, 1e-4);
  for (int i = 0; i < 20; ++i) {
    const double f = 10.0 * std::pow(500.0, i / 19.0), w = 2.0 * M_PI * f;
    const std::complex<double> s(0.0, w);
    const std::complex<double> eq4 = 6.4013 * 2.467e15 / (s * s * (s * s + 2.513e3 * s + 2.467e8));
    EXPECT_LT(std::abs(freqresp(linear->spec().continuous, w) / eq4 - 1.0), 1e-9) << f << " Hz";
  }
}

TEST(Cnf, LyapunovResidualAndSmithIteration) {
  // P = Acl' P Acl + W (9) for stable matrices of order 2..6: residual below 1e-12 relative, and
  // equal to the independently summed series P = sum_k (Acl')^k W Acl^k within 1e-9 relative.
  for (int n = 2; n <= 6; ++n) {
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = std::sin(1.0 + 3.0 * i + 7.0 * j + n);
    A *= 0.9 / A.eigenvalues().cwiseAbs().maxCoeff();
    Eigen::MatrixXd L = Eigen::MatrixXd::Identity(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < i; ++j) L(i, j) = 0.3 * std::cos(i + 2.0 * j);
    const Eigen::MatrixXd W = L * L.transpose();
    const Eigen::MatrixXd P = solve_discrete_lyapunov(A, W);
    EXPECT_LT((P - A.transpose() * P * A - W).norm() / W.norm(), 1e-12) << "n = " << n;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n), term = W;
    for (int k = 0; k < 2000; ++k) {
      S += term;
      term = A.transpose() * term * A;
    }
    EXPECT_LT((P - S).norm() / S.norm(), 1e-9) << "n = " << n;
    EXPECT_GT(P.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff(), 0.0);
  }
  Eigen::MatrixXd unstable = Eigen::MatrixXd::Identity(2, 2) * 1.01;
  EXPECT_THROW(solve_discrete_lyapunov(unstable, Eigen::MatrixXd::Identity(2, 2)),
               std::invalid_argument);
}

TEST(Cnf, GGivesUnitSteadyStateGainAndHIsTheSteadyInput) {
  // A plant with no integrator (G != -F1, H != 0): x1' = x2, x2' = -w^2 x1 - 2 z w x2 + u, ZOH at
  // 1e-3 s, and the rigid body (40). Simulating the linear law (7) to steady state gives y = r and
  // u = H r (15).
  CnfDesignModel osc;
  const double w = 50.0, z = 0.2, T = 1e-3;
  const Eigen::Matrix2d Ac{{0.0, 1.0}, {-w * w, -2.0 * z * w}};
  // Exact ZOH by a long Taylor series (no shared code with the law's design).
  Eigen::Matrix2d Ad = Eigen::Matrix2d::Identity(), term = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d integ = Eigen::Matrix2d::Identity() * T, iterm = Eigen::Matrix2d::Identity() * T;
  for (int k = 1; k < 40; ++k) {
    term = term * Ac * T / k;
    Ad += term;
    iterm = iterm * Ac * T / (k + 1);
    integ += iterm;
  }
  osc.A = Ad;
  osc.B = integ * Eigen::Vector2d(0.0, 1.0);
  osc.C = Eigen::RowVectorXd{{1.0, 0.0}};
  osc.sample_time_s = T;
  osc.u_max = 1e9;
  for (const CnfDesignModel& m : {osc, paper_model()}) {
    const Eigen::RowVectorXd F =
        place_poles(m.A, m.B, damped_pair(0.5, 2.0 * M_PI * 20.0, m.sample_time_s));
    const CnfGains g = cnf_gains(m, F, Eigen::MatrixXd::Identity(2, 2), 0.0);
    const double r = 7.0;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
    double u = 0.0;
    for (int k = 0; k < 20000; ++k) {
      u = (F * x)(0) + g.G * r;  // (7)
      x = m.A * x + m.B * u;
    }
    EXPECT_NEAR((m.C * x)(0), r, 1e-9 * r);
    EXPECT_NEAR(u, g.H * r, 1e-9 * (1.0 + std::abs(u)));
    EXPECT_LT((x - g.Ge * r).norm(), 1e-9 * r);  // x_e of (13)
  }
}

TEST(Cnf, PrintedGainsArePolePlacementsAndBtPAplusBFForAPositiveDiagonalW) {
  // How we read (41)-(44): F puts A + BF at damping 0.3 with wn 150 Hz (100 um) and 127 Hz (300
  // um); the printed H is the nonlinear gain N = B'P(A + BF) for a positive definite diagonal W.
  const CnfDesignModel m = paper_model();
  const struct {
    int r;
    double wn_hz;
  } cases[] = {{100, 150.0}, {300, 127.0}};
  for (const auto& c : cases) {
    const CnfGains g = paper_cnf_gains(m, c.r);
    EXPECT_NEAR(g.damping, 0.3, 1e-4) << c.r;
    EXPECT_NEAR(g.natural_freq_rad_s / (2.0 * M_PI), c.wn_hz, 0.05) << c.r;
    EXPECT_GT(g.W(0, 0), 0.0);
    EXPECT_GT(g.W(1, 1), 0.0);
    const Eigen::RowVectorXd N =
        m.B.transpose() * g.P * (m.A + m.B * g.F);  // from the fitted W via (9)
    EXPECT_NEAR(N(0) / g.N(0), 1.0, 1e-9) << c.r;
    EXPECT_NEAR(N(1) / g.N(1), 1.0, 1e-9) << c.r;
    EXPECT_LT(g.beta, g.rho_star) << "Theorem 1's bound";
    EXPECT_NEAR(g.G, -g.F(0),
                1e-12);  // (8) for the rigid body: G = -F1, so H (12) = 0 = G_r of (42)
    EXPECT_NEAR(g.H, 0.0, 1e-12);
    EXPECT_NEAR(g.Ge(0), 1.0, 1e-12);  // x_e = [r, 0]', (42)
    EXPECT_NEAR(g.Ge(1), 0.0, 1e-12);
  }
}

TEST(Cnf, DesignProcedureReproducesThePrintedDesigns) {
  // Sec. IV's procedure with CnfDesignSpec's defaults: F within 0.5 % of the printed gains; the
  // nonlinear feedback at rho = -beta, beta N, within 10 % of the printed beta H (W and beta are
  // not printed, only their product matters: scaling W scales N and rho* alike and the root-locus
  // beta inversely).
  const CnfDesignModel m = paper_model();
  for (int r : {100, 300}) {
    const CnfGains p = paper_cnf_gains(m, r);
    const CnfGains d = design_cnf(m, r, CnfDesignSpec{});
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(d.F(i) / p.F(i), 1.0, 5e-3) << r << " F" << i;
      EXPECT_NEAR(d.beta * d.N(i) / (p.beta * p.N(i)), 1.0, 0.10) << r << " beta N" << i;
    }
    // The linear part at the seek start stays within the input limit (Lemma 1).
    EXPECT_LE(std::abs(d.F(0) * r), 0.97 * 3.0 + 1e-9);
    // At rho = -beta both closed-loop poles of (38) are real and stable.
    for (const auto& z : cnf_poles(m, d, -d.beta)) {
      EXPECT_LT(std::abs(z.imag()), 1e-12);
      EXPECT_LT(std::abs(z), 1.0);
    }
  }
}

TEST(Cnf, RhoOfEq39) {
  // (39) as printed, -1.5820 beta (e^{-|1 - y/r|} - 0.3679), with y0 = 0 so eps = 1 - y/r; 1e-4
  // relative.
  const double beta = 1.36, r = 100.0;
  for (double y : {0.0, 10.0, 50.0, 90.0, 99.0, 100.0, 120.0, 199.0}) {
    const double printed = -1.5820 * beta * (std::exp(-std::abs(1.0 - y / r)) - 0.3679);
    EXPECT_NEAR(cnf_rho(beta, (r - y) / r), printed, 1e-4 * beta) << y;
  }
  EXPECT_DOUBLE_EQ(cnf_rho(beta, 0.0), -beta);
  EXPECT_DOUBLE_EQ(cnf_rho(beta, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(cnf_rho(beta, 1.5), 0.0);  // clipped: (39) would be positive here
  EXPECT_DOUBLE_EQ(cnf_rho(beta, -1.5), 0.0);
}

struct LoopResult {
  std::vector<double> u, y;
};

// Runs a law on a plant in lockstep (as scenario::run_lockstep does) for one seek from 0 to
// `target` at k = 0.
LoopResult run(ControlLaw& law, plant::PlantEmulator& emu, double target, int n) {
  LoopResult r;
  const plant::PlantSample* s = &emu.start(0.0);
  law.reset(0.0);
  ControlInput in;
  in.reference.target = target;
  in.reference.seek_id = 1;
  ControlOutput out;
  for (int k = 0; k < n; ++k) {
    in.seq = k;
    in.measured = s->measured;
    EXPECT_EQ(law.update(in, out), UpdateStatus::ok);
    r.u.push_back(out.u[0]);
    r.y.push_back(s->measured);
    s = &emu.step(&out);
  }
  return r;
}

TEST(Cnf, WithRhoZeroEqualsTheLinearLawSampleForSample) {
  // An independent implementation of (7) with the estimator (47) as printed, on the 4th-order plant
  // with sensor noise: u_k = sat(F [y_k - r, v^_k]), v^_k = 0.6 v^_{k-1} + 5121 u_{k-1} + 4000 (y_k
  // - y_{k-1}).
  auto model = load_plant("cnf_st31276a");
  const LawContext ctx(model->design_model());
  CnfLaw law(load_cnf(Config::load_file(kRoot + "/config/controllers/cnf.yaml"), ctx));
  law.disable_nonlinear_part(true);
  const Config noise = Config::parse("sensor_noise_sigma: 0.05\n", "noise");
  plant::PlantEmulator emu(std::move(model), plant::make_disturbances(noise, ctx.plant, 3));
  const double r = 300.0, F0 = -9.7076e-3, F1 = -7.7886e-6;
  const LoopResult got = run(law, emu, r, 400);
  double v = 0.0, y_prev = 0.0, u_prev = 0.0;
  for (size_t k = 0; k < got.u.size(); ++k) {
    v = 0.6 * v + 5121.0 * u_prev + 4000.0 * (got.y[k] - y_prev);
    y_prev = got.y[k];
    const double u = std::clamp(F0 * (got.y[k] - r) + F1 * v, -3.0, 3.0);
    ASSERT_NEAR(got.u[k], u, 1e-12) << "k = " << k;
    u_prev = u;
  }
}

TEST(Cnf, InputNeverExceedsTheLimit) {
  // A 1000 um seek with the 300 um gains (the linear part saturates) and a seek back, with noise.
  auto model = load_plant("cnf_st31276a");
  const LawContext ctx(model->design_model());
  CnfLaw law(load_cnf(Config::load_file(kRoot + "/config/controllers/cnf.yaml"), ctx));
  const Config noise = Config::parse("sensor_noise_sigma: 0.1\n", "noise");
  plant::PlantEmulator emu(std::move(model), plant::make_disturbances(noise, ctx.plant, 5));
  const LoopResult got = run(law, emu, 1000.0, 600);
  double peak = 0.0;
  for (double u : got.u) peak = std::max(peak, std::abs(u));
  EXPECT_LE(peak, 3.0);
  EXPECT_DOUBLE_EQ(peak, 3.0);  // it did saturate
  EXPECT_EQ(law.active_gains().design_seek, 300.0);
}

TEST(Cnf, ScheduleSelectsTheSmallestDesignCoveringTheSeek) {
  auto model = load_plant("cnf_st31276a");
  const LawContext ctx(model->design_model());
  const CnfLawConfig c =
      load_cnf(Config::load_file(kRoot + "/config/controllers/cnf_scheduled.yaml"), ctx);
  ASSERT_EQ(c.schedule.size(), 31u);
  EXPECT_NEAR(c.schedule.front().design_seek, 1.0, 1e-12);
  EXPECT_NEAR(c.schedule.back().design_seek, 1000.0, 1e-9);
  CnfLaw law(c);
  plant::PlantEmulator emu(std::move(model), plant::DisturbanceSet{});
  run(law, emu, 250.0, 5);
  EXPECT_GE(law.active_gains().design_seek, 250.0);
  EXPECT_LT(law.active_gains().design_seek, 250.0 * std::pow(1000.0, 1.0 / 30.0) + 1e-9);
  // Longer seeks get slower linear parts, never above the 150 Hz cap.
  for (size_t i = 1; i < c.schedule.size(); ++i)
    EXPECT_LE(c.schedule[i].natural_freq_rad_s, c.schedule[i - 1].natural_freq_rad_s + 1e-9);
  EXPECT_NEAR(c.schedule.front().natural_freq_rad_s / (2.0 * M_PI), 150.0, 0.05);
}

TEST(Cnf, YamlErrorsNameFileAndKey) {
  auto model = load_plant("cnf_st31276a");
  const LawContext ctx(model->design_model());
  try {
    load_cnf(Config::parse("law: cnf\nu_max: 3\ngains:\n  - { seek_length: 100, F: [-0.01, -1e-5, "
                           "0], H: [0.01, 2e-5], beta: 1 }\n",
                           "bad_cnf.yaml"),
             ctx);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_cnf.yaml:4: gains[0].F: expected 2 numbers"),
              std::string::npos)
        << e.what();
  }
  try {
    load_cnf(Config::parse(
                 "law: cnf\nu_max: 3\ngains:\n  - { seek_length: 100, F: [-0.013481, -9.2629e-6], "
                 "H: [0.0135, 2.58562e-5], beta: 50 }\n",
                 "beta.yaml"),
             ctx);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("beta.yaml:4: gains[0].beta: expected"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hddservo::controller
