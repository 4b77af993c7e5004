// Disturbance sources: variances and spectral peaks against analytic values, determinism by seed,
// the RRO table against its Fourier coefficients, CSV replay and its error messages.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "plant/disturbance.hpp"
#include "plant/disturbance_sources.hpp"
#include "tests/common/fifo_release.hpp"

namespace hddservo::plant {
namespace {

constexpr double kTs = 60.0 / 7200.0 / 220.0;  // IEEJ benchmark PES sample time [s]
constexpr double kPi = std::numbers::pi;

PlantInfo ieej_info() {
  PlantInfo info;
  info.name = "ieej_v1";
  info.sample_time_s = kTs;
  info.control_substeps = 2;
  return info;
}

Config disturbances(const std::string& yaml) {
  return Config::parse("disturbances: " + yaml, "test.yaml").at("disturbances");
}

std::vector<double> draw(Disturbance& d, size_t n) {
  std::vector<double> x(n);
  for (auto& v : x) v = d.next();
  return x;
}

double mean_of(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v;
  return s / x.size();
}

double variance_of(const std::vector<double>& x) {
  const double m = mean_of(x);
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return s / (x.size() - 1);
}

// Averaged Hann periodogram (independent of monitor/spectrum): frequency of the largest bin [Hz].
double peak_frequency(const std::vector<double>& x, double T, int L) {
  Eigen::FFT<double> fft;
  std::vector<double> acc(L / 2 + 1, 0.0), seg(L);
  std::vector<std::complex<double>> X;
  for (size_t start = 0; start + L <= x.size(); start += L / 2) {
    for (int n = 0; n < L; ++n) seg[n] = x[start + n] * (0.5 - 0.5 * std::cos(2.0 * kPi * n / L));
    fft.fwd(X, seg);
    for (int k = 0; k <= L / 2; ++k) acc[k] += std::norm(X[k]);
  }
  int best = 1;
  for (int k = 1; k <= L / 2; ++k)
    if (acc[k] > acc[best]) best = k;
  return best / (L * T);
}

// ---------------------------------------------------------------------------------------------
TEST(WhiteNoiseSources, SensorAndForceSigmaPerCall) {
  const auto set = make_disturbances(
      disturbances("{ sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4 }"), ieej_info(), 7);
  ASSERT_EQ(set.sensor.size(), 1u);
  ASSERT_EQ(set.input.size(), 1u);
  const size_t n = 1'000'000;
  const auto s = draw(*set.sensor[0], n);
  const auto f = draw(*set.input[0], n);
  // Sample variance of N Gaussian draws: relative std sqrt(2/N) = 0.14 %; tolerance 1 % (7 sigma).
  EXPECT_NEAR(std::sqrt(variance_of(s)), 0.015, 0.015 * 0.005);
  EXPECT_NEAR(std::sqrt(variance_of(f)), 1.0e-4, 1.0e-4 * 0.005);
  // Mean: std sigma / sqrt(N); tolerance 5 of those.
  EXPECT_NEAR(mean_of(s), 0.0, 5.0 * 0.015 / 1000.0);
}

TEST(WhiteNoiseSources, ForceSigmaAtSampleScalesBySqrtSubsteps) {
  // The benchmark's "1 sigma with sampling Ts": per sub-sample Ts/2 the same PSD needs sigma
  // sqrt(2).
  const auto set = make_disturbances(
      disturbances("{ force_noise_sigma: 1.0e-4, force_noise_sigma_at: sample }"), ieej_info(), 7);
  const auto f = draw(*set.input[0], 1'000'000);
  EXPECT_NEAR(std::sqrt(variance_of(f)), 1.0e-4 * std::sqrt(2.0), 1.0e-4 * std::sqrt(2.0) * 0.005);
}

// ---------------------------------------------------------------------------------------------
TEST(ResonantNoiseTest, DiscretisationMatchesClosedFormAndStationaryCovariance) {
  // e^{AT} of A = [[0, w], [-w, -2 zeta w]] in closed form (underdamped, wd = w sqrt(1 - zeta^2)):
  //   Ad = e^{-zeta w T} [[c + zeta/r s, s/r], [-s/r, c - zeta/r s]], c = cos wd T, s = sin wd T, r
  //   = sqrt(1-zeta^2).
  const std::vector<ResonantMode> modes = {
      {900.0, 0.01, 0.05}, {5000.0, 0.002, 0.01}, {1200.0, 0.3, 0.02}};
  ResonantNoise noise("t", modes, kTs, 1);
  for (size_t i = 0; i < modes.size(); ++i) {
    const double w = 2.0 * kPi * modes[i].frequency_hz, z = modes[i].zeta,
                 r = std::sqrt(1.0 - z * z);
    const double e = std::exp(-z * w * kTs), c = std::cos(w * r * kTs), s = std::sin(w * r * kTs);
    Eigen::Matrix2d expected;
    expected << e * (c + z / r * s), e * s / r, -e * s / r, e * (c - z / r * s);
    EXPECT_LT((noise.transition(i) - expected).cwiseAbs().maxCoeff(), 1e-12) << "mode " << i;
    // The stationary covariance P = sigma^2 I satisfies P = Ad P Ad^T + L L^T (to rounding).
    const Eigen::Matrix2d P = modes[i].rms * modes[i].rms * Eigen::Matrix2d::Identity();
    const Eigen::Matrix2d residual = noise.transition(i) * P * noise.transition(i).transpose() +
                                     noise.noise_factor(i) * noise.noise_factor(i).transpose() - P;
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-14 * P(0, 0) + 1e-300) << "mode " << i;
  }
}

// The benchmark's flutter table, typed in from IEEJ NSS HDD benchmark Ver.1, hdd_distparam_v1.m
// (FlutterFreq [Hz], FlutterFreqZeta, AmpFlutterDist [track] before the scl = sqrt(2 Ts) factor);
// not read from the code under test, so a typo in plant/disturbance_sources.cpp fails here.
struct TypedMode {
  double frequency_hz, zeta, amplitude;
};
constexpr TypedMode kBenchmarkFlutter[] = {
    {750, 0.01, 0.09},   {780, 0.01, 0.17},   {900, 0.01, 0.20},
    {1020, 0.01, 0.17},  {1080, 0.005, 0.06}, {1230, 0.01, 0.09},
    {1800, 0.005, 0.06}, {3000, 0.002, 0.06}, {5000, 0.002, 0.12}};

TEST(ResonantNoiseTest, IeejFlutterTableIsTheBenchmarksTable) {
  const auto& modes = ieej_flutter_modes();
  ASSERT_EQ(modes.size(), std::size(kBenchmarkFlutter));
  for (size_t i = 0; i < modes.size(); ++i) {
    EXPECT_EQ(modes[i].frequency_hz, kBenchmarkFlutter[i].frequency_hz) << "mode " << i;
    EXPECT_EQ(modes[i].zeta, kBenchmarkFlutter[i].zeta) << "mode " << i;
    EXPECT_EQ(modes[i].amplitude, kBenchmarkFlutter[i].amplitude) << "mode " << i;
  }
  // The benchmark's white-noise PSD: Ts = 60 / 7200 rpm / 220 sectors [s] (hdd_plantparam_v1.m,
  // num_servo).
  EXPECT_DOUBLE_EQ(kIeejNoisePsd, 60.0 / 7200.0 / 220.0);
}

TEST(ResonantNoiseTest, IeejFlutterVarianceEqualsAnalytic) {
  // Analytic, per mode, for the benchmark's A 2 zeta w^2 / (s^2 + 2 zeta w s + w^2) driven by white
  // noise of two-sided PSD S_w = Ts: sigma_i^2 = S_w A_i^2 (2 zeta_i w_i^2)^2 / (4 zeta_i w_i^3) =
  // Ts A_i^2 zeta_i w_i. Summed over the typed table: sum A^2 zeta w = 7.904373 1/s (by hand,
  // python3), sigma^2 = 2.994081e-4 track^2.
  double sum = 0.0;
  for (const auto& m : kBenchmarkFlutter)
    sum += m.amplitude * m.amplitude * m.zeta * 2.0 * kPi * m.frequency_hz;
  EXPECT_NEAR(sum, 7.904373, 1e-6);
  const double expected = kTs * sum;
  const auto set =
      make_disturbances(disturbances("{ flutter: { preset: ieej_v1 } }"), ieej_info(), 3);
  ASSERT_EQ(set.output.size(), 1u);
  const auto* flutter = dynamic_cast<const ResonantNoise*>(set.output[0].get());
  ASSERT_NE(flutter, nullptr);
  // Each mode's rms from the typed table (an error in one mode's rms or in resonant_rms fails
  // here).
  ASSERT_EQ(flutter->modes().size(), std::size(kBenchmarkFlutter));
  for (size_t i = 0; i < std::size(kBenchmarkFlutter); ++i) {
    const auto& m = kBenchmarkFlutter[i];
    const double rms = m.amplitude * std::sqrt(kTs * m.zeta * 2.0 * kPi * m.frequency_hz);
    EXPECT_NEAR(flutter->modes()[i].rms, rms, 1e-12 * rms) << "mode " << i;
    EXPECT_EQ(flutter->modes()[i].frequency_hz, m.frequency_hz) << "mode " << i;
    EXPECT_EQ(flutter->modes()[i].zeta, m.zeta) << "mode " << i;
  }
  EXPECT_NEAR(flutter->variance(), 2.994081e-4, 1e-9);
  EXPECT_NEAR(flutter->variance(), expected, 1e-12 * expected);
  // 200 s of samples. A narrow-band mode's sample variance has relative std 1/sqrt(T_run zeta w);
  // for this sum it is 0.4 %; tolerance 2 % (5 sigma).
  const auto x = draw(*set.output[0], static_cast<size_t>(200.0 / kTs));
  EXPECT_NEAR(variance_of(x), expected, 0.02 * expected);
}

TEST(ResonantNoiseTest, NoisePsdAndScaleKeys) {
  // sigma^2 = A^2 zeta w S_w: one mode, S_w = 1e-4, scale 2 -> A = 0.2.
  const auto set =
      make_disturbances(disturbances("{ flutter: { modes: [ { frequency_hz: 1000, zeta: 0.05, "
                                     "amplitude: 0.1 } ], noise_psd: 1.0e-4, scale: 2 } }"),
                        ieej_info(), 3);
  const double expected = 0.2 * 0.2 * 0.05 * 2.0 * kPi * 1000.0 * 1e-4;
  const auto x = draw(*set.output[0], static_cast<size_t>(50.0 / kTs));
  // Relative std 1/sqrt(50 s * 314 /s) = 0.8 %; tolerance 4 % (5 sigma).
  EXPECT_NEAR(variance_of(x), expected, 0.04 * expected);
}

TEST(ResonantNoiseTest, SpectralPeakAtModeFrequency) {
  // Largest bin of the PSD within one bin of the resonance peak w sqrt(1 - 2 zeta^2)
  // (resolution 3.2 Hz).
  for (const auto& [f, zeta] :
       std::vector<std::pair<double, double>>{{780.0, 0.01}, {3000.0, 0.002}}) {
    ResonantNoise noise("t", {{f, zeta, 0.1}}, kTs, 11);
    const auto x = draw(noise, static_cast<size_t>(20.0 / kTs));
    const int L = 8192;
    EXPECT_NEAR(peak_frequency(x, kTs, L), f * std::sqrt(1.0 - 2.0 * zeta * zeta), 1.0 / (L * kTs))
        << f << " Hz";
  }
}

TEST(AudioVibration, PresetsPeakWhereThePaperSaysAndHaveTheirLevels) {
  const double main_peak[] = {1200.0, 900.0, 2500.0};  // FSSMC paper, sec. 5
  for (int p = 1; p <= 3; ++p) {
    const auto set = make_disturbances(
        disturbances("{ audio_vibration: { preset: " + std::to_string(p) + " } }"), ieej_info(), 5);
    ASSERT_EQ(set.output.size(), 1u);
    double expected = 0.0;
    for (const auto& m : audio_vibration_preset(p)) expected += m.rms * m.rms;
    const auto x = draw(*set.output[0], static_cast<size_t>(40.0 / kTs));
    // Narrowest main peak: zeta w = 0.01 * 2 pi 2500 = 157 /s; relative std 1/sqrt(40 * 157) = 1.3
    // %; tolerance 6.5 % (5 sigma).
    EXPECT_NEAR(variance_of(x), expected, 0.065 * expected) << "preset " << p;
    const int L = 8192;
    EXPECT_NEAR(peak_frequency(x, kTs, L), main_peak[p - 1],
                1.5 / (L * kTs) + main_peak[p - 1] * 0.02 * 0.02)
        << "preset " << p;
  }
}

TEST(AudioVibration, BandwidthMeansTwoZetaF) {
  const auto a = make_disturbances(disturbances("{ audio_vibration: { peaks: [ { frequency_hz: "
                                                "1000, bandwidth_hz: 40, level: 0.05 } ] } }"),
                                   ieej_info(), 5);
  const auto b = make_disturbances(
      disturbances(
          "{ audio_vibration: { peaks: [ { frequency_hz: 1000, zeta: 0.02, level: 0.05 } ] } }"),
      ieej_info(), 5);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.output[0]->next(), b.output[0]->next());
}

// ---------------------------------------------------------------------------------------------
TEST(Rro, HarmonicsPresetHasTheBenchmarksHarmonicAmplitudesAndRepeatsEachRevolution) {
  const auto set =
      make_disturbances(disturbances("{ rro: { preset: ieej_v1_harmonics } }"), ieej_info(), 4);
  ASSERT_EQ(set.output.size(), 1u);
  const int N = 220;
  const auto x = draw(*set.output[0], 3 * N);
  for (int k = 0; k < 2 * N; ++k) ASSERT_EQ(x[k], x[k + N]) << "sample " << k;
  // DFT of one revolution: |X_h| 2 / N is the amplitude of harmonic h (120 h Hz); the others are 0.
  const double amp[] = {0.0, 0.15, 0.03, 0.006, 0.0, 0.0};
  for (int h = 1; h <= 5; ++h) {
    std::complex<double> X = 0.0;
    for (int n = 0; n < N; ++n) X += x[n] * std::polar(1.0, -2.0 * kPi * h * n / N);
    EXPECT_NEAR(2.0 * std::abs(X) / N, amp[h], 1e-12) << "harmonic " << h;
  }
}

// The benchmark's written-in sequence, read from the repository's copy of RROSequence.mat as CSV.
std::vector<double> written_in_from_csv() {
  std::ifstream in(std::string(HDD_SOURCE_DIR) + "/data/ieej/rro_sequence.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "sample,rro");
  std::vector<double> v;
  while (std::getline(in, line)) {
    const size_t comma = line.find(',');
    EXPECT_EQ(std::stoi(line.substr(0, comma)), static_cast<int>(v.size()));
    v.push_back(std::stod(line.substr(comma + 1)));
  }
  return v;
}

// preset ieej_v1 is SetRRO.m's table: sum_j A_j sin(2 pi F_j t_n + phi_j) + RROSequence(n), t_n = n
// Ts, F_j = j 7200/60 Hz, with the preset's fixed phases 0; computed here in the benchmark's form
// (time, not sector index), so it agrees with the library's 2 pi h n / N to rounding (1e-15 track).
TEST(Rro, BenchmarkPresetIsTheHarmonicsPlusTheWrittenInSequence) {
  const std::vector<double> written = written_in_from_csv();
  ASSERT_EQ(written.size(), 220u);
  EXPECT_EQ(written, ieej_rro_written_in());  // the typed-in table is the file, bit for bit
  const auto set = make_disturbances(disturbances("{ rro: { preset: ieej_v1 } }"), ieej_info(), 4);
  const auto x = draw(*set.output[0], 2 * 220);
  const double f_rev = 7200.0 / 60.0, amp[3] = {0.15, 0.03, 0.006};
  for (int n = 0; n < 440; ++n) {
    double expected = written[n % 220];
    const double t = (n % 220) * kTs;
    for (int j = 0; j < 3; ++j) expected += amp[j] * std::sin(2.0 * kPi * (j + 1) * f_rev * t);
    ASSERT_NEAR(x[n], expected, 1e-15) << "sample " << n;
  }
  // The sequence's own figures (data/ieej/README.md): peak-to-peak 0.09243 track.
  const auto [lo, hi] = std::minmax_element(written.begin(), written.end());
  EXPECT_NEAR(*hi - *lo, 0.09243, 5e-6);
}

TEST(Rro, PresetPhasesAreFixedOthersSeeded) {
  // The presets' phases do not move with the seed (a benchmark score must not depend on the noise
  // seed).
  const auto a = make_disturbances(disturbances("{ rro: { preset: ieej_v1 } }"), ieej_info(), 4);
  const auto c = make_disturbances(disturbances("{ rro: { preset: ieej_v1 } }"), ieej_info(), 5);
  EXPECT_EQ(draw(*a.output[0], 220), draw(*c.output[0], 220));
  // `phases_rad` moves them: harmonic 1 at pi/2 adds 0.15 (cos 0 - sin 0) at sector 0.
  const auto p = make_disturbances(
      disturbances("{ rro: { preset: ieej_v1, phases_rad: [1.5707963267948966, 0, 0] } }"),
      ieej_info(), 4);
  a.output[0]->restart();
  EXPECT_NEAR(p.output[0]->next() - a.output[0]->next(), 0.15, 1e-15);
  // Without a preset or phases_rad they are seeded.
  const std::string own = "{ rro: { sectors_per_revolution: 220, amplitudes: [0.1, 0.02] } }";
  const auto s4 = make_disturbances(disturbances(own), ieej_info(), 4);
  const auto s4b = make_disturbances(disturbances(own), ieej_info(), 4);
  const auto s5 = make_disturbances(disturbances(own), ieej_info(), 5);
  const auto xa = draw(*s4.output[0], 220), xb = draw(*s4b.output[0], 220),
             xc = draw(*s5.output[0], 220);
  EXPECT_EQ(xa, xb);
  EXPECT_NE(xa, xc);
}

TEST(Rro, BenchmarkPresetRefusesASecondWrittenInSequence) {
  try {
    make_disturbances(disturbances("{ rro: { preset: ieej_v1, written_in_sigma: 0.01 } }"),
                      ieej_info(), 1);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("test.yaml:1: disturbances.rro.written_in_sigma:"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("ieej_v1_harmonics"), std::string::npos) << e.what();
  }
}

TEST(Rro, ExplicitPhasesAndWrittenInSequence) {
  // 4 sectors, harmonic 1 at amplitude 1 and phase pi/2: cos(2 pi n / 4) = 1, 0, -1, 0; plus
  // written-in.
  const auto set = make_disturbances(
      disturbances(
          "{ rro: { sectors_per_revolution: 4, amplitudes: [1.0], phases_rad: [1.5707963267948966],"
          " written_in: [0.1, 0.2, 0.3, 0.4] } }"),
      ieej_info(), 4);
  const auto x = draw(*set.output[0], 4);
  const double expected[] = {1.1, 0.2, -0.7, 0.4};
  for (int n = 0; n < 4; ++n) EXPECT_NEAR(x[n], expected[n], 1e-15) << n;
}

TEST(Rro, RefusesASectorCountThatDoesNotMatchThePlantsSampleTime) {
  PlantInfo cnf;
  cnf.sample_time_s = 1e-4;
  try {
    make_disturbances(disturbances("{ rro: { preset: ieej_v1 } }"), cnf, 1);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("test.yaml:1: disturbances.rro.preset:"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("not 7200"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
class CsvTest : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const auto dir = std::filesystem::path(::testing::TempDir()) / "hddservo_disturbance_test";
    std::filesystem::create_directories(dir);
    const auto path = (dir / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string error_of(const std::string& path) {
    try {
      read_csv_series(path);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
};

// A data file that is not a regular file is refused at once, naming the file and what was expected:
// a FIFO is never opened for a blocking read (the refusal comes in well under the 3 s after which
// the stand-by writer would end such a read), a directory is not read as an empty file.
TEST_F(CsvTest, AFifoOrADirectoryIsRefusedAtOnceNamingTheFile) {
  const auto dir = std::filesystem::path(::testing::TempDir()) /
                   ("hddservo_csv_kinds_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string fifo = (dir / "vib.csv").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto [msg, elapsed_s] =
      test_support::read_with_the_fifo_released_after_3_s(fifo, [&] { return error_of(fifo); });
  EXPECT_EQ(msg,
            fifo + ": a FIFO (named pipe), expected a regular CSV file (a disturbance data file)");
  EXPECT_LT(elapsed_s, 1.0);
  EXPECT_EQ(error_of(dir.string()),
            dir.string() + ": a directory, expected a regular CSV file (a disturbance data file)");
  // Past the limit, refused by its size before it is read (a sparse file: no 64 MiB written).
  const std::string huge = (dir / "huge.csv").string();
  std::ofstream(huge) << "sample,vib\n0,1\n";
  std::filesystem::resize_file(huge, kMaxDataFileBytes + 1);
  EXPECT_EQ(error_of(huge), huge + ": " + std::to_string(kMaxDataFileBytes + 1) +
                                " bytes, too large: the limit of a disturbance data file is " +
                                std::to_string(kMaxDataFileBytes) + " bytes");
  std::filesystem::remove_all(dir);
}

TEST_F(CsvTest, SampleIndexReplayInterpolatesAndEnds) {
  const auto path = write("s.csv", "# a comment\nsample,vib\n0,1.0\n2,3.0\n4,-1.0\n");
  const auto set = make_disturbances(
      disturbances("{ replay: [ { file: " + path + ", at: output, after_end: hold } ] }"),
      ieej_info(), 1);
  ASSERT_EQ(set.output.size(), 1u);
  const auto x = draw(*set.output[0], 7);
  const std::vector<double> expected = {1.0, 2.0, 3.0, 1.0, -1.0, -1.0, -1.0};
  EXPECT_EQ(x, expected);
}

TEST_F(CsvTest, TimeReplayAtTheSubSamplePeriodForInputs) {
  // Rows every Ts; the input is called every Ts/2, so every other value is a midpoint.
  const auto path =
      write("t.csv", "time_s,force\n0," + std::to_string(0.0) + "\n" + std::to_string(kTs) +
                         ",1.0\n" + std::to_string(2 * kTs) + ",2.0\n");
  CsvReplay r("r", read_csv_series(path), kTs / 2, AfterEnd::zero, 1.0);
  const auto x = draw(r, 6);
  // std::to_string keeps 6 decimals, so the row times are Ts rounded to 1e-6 s: tolerance 3 % of a
  // step.
  const std::vector<double> expected = {0.0, 0.5, 1.0, 1.5, 2.0, 0.0};
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(x[i], expected[i], 0.03) << i;
}

TEST_F(CsvTest, RepeatWrapsWithThePeriodOfTheRecord) {
  const auto path = write("r.csv", "sample,v\n0,1\n1,2\n2,3\n");
  CsvReplay r("r", read_csv_series(path), kTs, AfterEnd::repeat, 2.0);
  const std::vector<double> expected = {2, 4, 6, 2, 4, 6, 2};
  EXPECT_EQ(draw(r, 7), expected);
  r.restart();
  EXPECT_EQ(draw(r, 7), expected);
}

// A pause of the plant's model (plant/plant_node.hpp): the disk turns on, so a rotation-locked or
// recorded source moves on by the calls it missed, to the same values, bit for bit, as a twin
// called through them; a stationary random source is left where it was.
TEST_F(CsvTest, LettingTimePassMovesRecordsAndTheRroOnAndLeavesNoiseWhereItWas) {
  const auto path = write("p.csv", "sample,v\n0,1\n1,2.5\n3,-4\n7,8\n");
  for (AfterEnd end : {AfterEnd::zero, AfterEnd::hold, AfterEnd::repeat})
    for (int64_t pause :
         {1, 2, 5, 8, 17, 1000}) {  // inside a row gap, onto a row, past the end, many repeats
      CsvReplay paused("r", read_csv_series(path), kTs, end, 1.0),
          twin("r", read_csv_series(path), kTs, end, 1.0);
      (void)draw(paused, 3);
      (void)draw(twin, 3 + static_cast<size_t>(pause));
      paused.let_time_pass(pause);
      EXPECT_EQ(draw(paused, 30), draw(twin, 30))
          << "after_end " << static_cast<int>(end) << ", pause " << pause;
    }
  auto rro = make_disturbances(disturbances("{ rro: { preset: ieej_v1 } }"), ieej_info(), 4);
  auto rro_twin = make_disturbances(disturbances("{ rro: { preset: ieej_v1 } }"), ieej_info(), 4);
  (void)draw(*rro.output[0], 100);
  (void)draw(*rro_twin.output[0], 100 + 3 * 220 + 37);
  rro.let_time_pass(3 * 220 + 37, 2);  // three revolutions and 37 sectors
  EXPECT_EQ(draw(*rro.output[0], 500), draw(*rro_twin.output[0], 500));
  // Noise: the next draws are the ones it would have given without the pause.
  auto noise = make_disturbances(
      disturbances("{ sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4 }"), ieej_info(), 4);
  auto noise_twin = make_disturbances(
      disturbances("{ sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4 }"), ieej_info(), 4);
  noise.let_time_pass(50, 2);
  EXPECT_EQ(draw(*noise.sensor[0], 20), draw(*noise_twin.sensor[0], 20));
  EXPECT_EQ(draw(*noise.input[0], 20), draw(*noise_twin.input[0], 20));
}

TEST_F(CsvTest, ErrorsNameFileAndLine) {
  const auto bad_number = write("bad_number.csv", "sample,v\n0,1\n1,abc\n");
  EXPECT_NE(
      error_of(bad_number).find(bad_number + ":3: column 'v': expected a number, got \"abc\""),
      std::string::npos)
      << error_of(bad_number);
  const auto not_increasing = write("not_increasing.csv", "time_s,v\n0.0,1\n0.1,1\n\n0.1,2\n");
  EXPECT_NE(
      error_of(not_increasing).find(not_increasing + ":5: column 'time_s' must increase strictly"),
      std::string::npos)
      << error_of(not_increasing);
  const auto bad_header = write("bad_header.csv", "t,v\n0,1\n");
  EXPECT_NE(error_of(bad_header)
                .find(bad_header + ":1: the first column must be \"time_s\" or \"sample\""),
            std::string::npos)
      << error_of(bad_header);
  const auto fields = write("fields.csv", "sample,v\n0,1\n1,2,3\n");
  EXPECT_NE(error_of(fields).find(fields + ":3: expected 2 comma-separated fields"),
            std::string::npos)
      << error_of(fields);
  const auto empty = write("empty.csv", "sample,v\n");
  EXPECT_NE(error_of(empty).find(empty + ": no data rows"), std::string::npos) << error_of(empty);
  EXPECT_NE(error_of("/nonexistent/x.csv").find("/nonexistent/x.csv: cannot open the file"),
            std::string::npos);
}

TEST_F(CsvTest, WrittenInFromCsv) {
  const auto path = write("wi.csv", "sample,wi\n0,0.5\n1,-0.5\n2,0.25\n");
  const auto set = make_disturbances(
      disturbances("{ rro: { sectors_per_revolution: 3, written_in_csv: " + path + " } }"),
      ieej_info(), 1);
  const std::vector<double> expected = {0.5, -0.5, 0.25, 0.5};
  EXPECT_EQ(draw(*set.output[0], 4), expected);
}

// ---------------------------------------------------------------------------------------------
const char* kFullSet =
    "{ sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4, flutter: { preset: ieej_v1 },"
    "  rro: { preset: ieej_v1_harmonics, written_in_sigma: 0.01 }, audio_vibration: { preset: 2 } "
    "}";

std::vector<double> run_all(DisturbanceSet& set, int n) {
  std::vector<double> x;
  for (int k = 0; k < n; ++k)
    for (auto* g : {&set.sensor, &set.output, &set.input})
      for (auto& d : *g) x.push_back(d->next());
  return x;
}

TEST(Determinism, SameSeedSameNumbersOtherSeedOtherNumbersRestartRepeats) {
  auto a = make_disturbances(disturbances(kFullSet), ieej_info(), 42);
  auto b = make_disturbances(disturbances(kFullSet), ieej_info(), 42);
  auto c = make_disturbances(disturbances(kFullSet), ieej_info(), 43);
  EXPECT_EQ(a.output.size(), 3u);
  const auto xa = run_all(a, 2000), xb = run_all(b, 2000), xc = run_all(c, 2000);
  EXPECT_EQ(xa, xb);  // bit for bit
  size_t same = 0;
  for (size_t i = 0; i < xa.size(); ++i) same += xa[i] == xc[i];
  EXPECT_EQ(same, 0u);
  a.restart();
  EXPECT_EQ(run_all(a, 2000), xa);
}

TEST(Determinism, AddingASourceDoesNotChangeAnother) {
  auto a = make_disturbances(disturbances("{ flutter: { preset: ieej_v1 } }"), ieej_info(), 42);
  auto b = make_disturbances(disturbances(kFullSet), ieej_info(), 42);
  EXPECT_EQ(draw(*a.output[0], 1000), draw(*b.output[0], 1000));
}

// Drawing in blocks (Disturbance::add_to, what the fast simulator's record uses) gives the numbers
// of next() bit for bit, and leaves each source where next() would: blocks of uneven sizes (odd
// ones split a Gaussian pair, long ones cross the sources' internal blocks), with next() calls
// between them.
TEST(Determinism, BlockDrawsEqualCallByCallDraws) {
  const std::string sets[] = {
      kFullSet, "{ rro: { preset: ieej_v1 }, audio_vibration: { preset: 1 } }",
      "{ flutter: { modes: [ { frequency_hz: 900, zeta: 0.01, amplitude: 0.2 } ] } }"};
  const size_t blocks[] = {1, 7, 2, 511, 513, 1, 1300, 3};
  for (const std::string& yaml : sets) {
    auto by_call = make_disturbances(disturbances(yaml), ieej_info(), 7);
    auto by_block = make_disturbances(disturbances(yaml), ieej_info(), 7);
    using Group = std::vector<std::unique_ptr<Disturbance>> DisturbanceSet::*;
    for (Group group : {&DisturbanceSet::sensor, &DisturbanceSet::output, &DisturbanceSet::input}) {
      for (size_t s = 0; s < (by_call.*group).size(); ++s) {
        Disturbance& a = *(by_call.*group)[s];
        Disturbance& b = *(by_block.*group)[s];
        for (size_t len : blocks) {
          const std::vector<double> expected = draw(a, len);
          std::vector<double> got(len, 0.25);  // add_to adds: start from a non-zero value
          b.add_to(got.data(), len);
          for (size_t i = 0; i < len; ++i)
            ASSERT_EQ(got[i], 0.25 + expected[i]) << yaml << " " << a.name() << " at " << i;
          ASSERT_EQ(a.next(), b.next())
              << yaml << " " << a.name() << ": the state after a block of " << len;
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
std::string config_error(const std::string& yaml, const PlantInfo& info = ieej_info()) {
  try {
    make_disturbances(disturbances(yaml), info, 1);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(BadInput, MessagesNameFileLineAndKey) {
  EXPECT_NE(config_error("{ flutter: { preset: ieej_v1, bogus: 1 } }")
                .find("test.yaml:1: disturbances.flutter.bogus: unknown key"),
            std::string::npos);
  EXPECT_NE(config_error("{ sensor_noise: 0.1 }")
                .find("test.yaml:1: disturbances.sensor_noise: unknown key"),
            std::string::npos);
  EXPECT_NE(
      config_error("{ audio_vibration: { preset: 4 } }")
          .find("disturbances.audio_vibration.preset: expected a whole number in [1, 3], got 4"),
      std::string::npos);
  EXPECT_NE(
      config_error("{ flutter: { modes: [ { frequency_hz: 900, zeta: -0.1, amplitude: 0.1 } ] } }")
          .find("disturbances.flutter.modes[0].zeta: expected a number in (0, 1], got -0.1"),
      std::string::npos)
      << config_error(
             "{ flutter: { modes: [ { frequency_hz: 900, zeta: -0.1, amplitude: 0.1 } ] } }");
  EXPECT_NE(config_error("{ flutter: ieej_v1 }").find("disturbances.flutter: expected a mapping"),
            std::string::npos);
  EXPECT_NE(config_error(
                "{ rro: { amplitudes: [0.1], sectors_per_revolution: 220, written_in: [1, 2] } }")
                .find("disturbances.rro.written_in: expected 220 values (one per sector), got 2"),
            std::string::npos);
  EXPECT_NE(config_error("{ replay: [ { file: x.csv, at: nowhere } ] }")
                .find("disturbances.replay[0].at: expected one of output, sensor, input"),
            std::string::npos);
  EXPECT_NE(config_error("{ sensor_noise_sigma: -1 }")
                .find("disturbances.sensor_noise_sigma: expected a number >= 0, got -1"),
            std::string::npos);
}

// Every enumerated disturbance key: a misspelt name is refused at its line with the key path and
// every name expected; the names written in a scenario give their sources.
TEST(BadInput, MisspeltEnumeratedNamesAreRefusedWithTheNamesExpected) {
  const auto error = [](const std::string& yaml) {
    try {
      make_disturbances(Config::parse(yaml, "d.yaml").at("disturbances"), ieej_info(), 1);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("disturbances:\n  flutter:\n    preset: ieej_v2\n"),
            "d.yaml:3: disturbances.flutter.preset: expected one of ieej_v1, got \"ieej_v2\"");
  EXPECT_EQ(error("disturbances:\n  rro:\n    preset: ieej_v1_harmonic\n"),
            "d.yaml:3: disturbances.rro.preset: expected one of ieej_v1, ieej_v1_harmonics, got "
            "\"ieej_v1_harmonic\"");
  EXPECT_EQ(error("disturbances:\n  force_noise_sigma: 1.0e-4\n  force_noise_sigma_at: samples\n"),
            "d.yaml:3: disturbances.force_noise_sigma_at: expected one of substep, sample, got "
            "\"samples\"");
  EXPECT_EQ(error("disturbances:\n  replay:\n    - file: x.csv\n      at: outptu\n"),
            "d.yaml:4: disturbances.replay[0].at: expected one of output, sensor, input, got "
            "\"outptu\"");
  EXPECT_EQ(
      error(
          "disturbances:\n  replay:\n    - file: x.csv\n      at: input\n      after_end: loop\n"),
      "d.yaml:5: disturbances.replay[0].after_end: expected one of zero, hold, repeat, got "
      "\"loop\"");
  // A list where a name belongs is refused the same way.
  EXPECT_EQ(error("disturbances:\n  flutter: { preset: [ieej_v1] }\n"),
            "d.yaml:2: disturbances.flutter.preset: expected one of ieej_v1, got a list");
}

// Each replay `at` name puts its source in its group, and each `after_end` name gives its end:
// rows 1, 2 at samples 0, 1, then 0 (zero), 2 held (hold) or the record again (repeat).
TEST_F(CsvTest, ReplayAtAndAfterEndNamesGiveTheirGroupAndEnd) {
  const auto path = write("names.csv", "sample,v\n0,1\n1,2\n");
  const std::vector<std::pair<std::string, int>> groups = {
      {"output", 0}, {"sensor", 1}, {"input", 2}};
  for (const auto& [at, group] : groups) {
    const auto set = make_disturbances(
        disturbances("{ replay: { file: " + path + ", at: " + at + " } }"), ieej_info(), 1);
    EXPECT_EQ(set.output.size(), group == 0 ? 1u : 0u) << at;
    EXPECT_EQ(set.sensor.size(), group == 1 ? 1u : 0u) << at;
    EXPECT_EQ(set.input.size(), group == 2 ? 1u : 0u) << at;
  }
  const std::vector<std::pair<std::string, std::vector<double>>> ends = {
      {"zero", {1, 2, 0, 0, 0}}, {"hold", {1, 2, 2, 2, 2}}, {"repeat", {1, 2, 1, 2, 1}}};
  for (const auto& [end, expected] : ends) {
    const auto set = make_disturbances(
        disturbances("{ replay: { file: " + path + ", at: output, after_end: " + end + " } }"),
        ieej_info(), 1);
    ASSERT_EQ(set.output.size(), 1u);
    EXPECT_EQ(draw(*set.output[0], 5), expected) << end;
  }
}

TEST(BadInput, CsvErrorsFromTheScenarioNameTheCsvFile) {
  const std::string err = config_error("{ replay: { file: /nonexistent/vib.csv, at: output } }");
  EXPECT_NE(err.find("/nonexistent/vib.csv: cannot open the file"), std::string::npos) << err;
}

}  // namespace
}  // namespace hddservo::plant
