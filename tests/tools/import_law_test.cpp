// servo import-law (tools/import_law.hpp): .mat files written here with matio, in MATLAB v5 and
// v7.3 (HDF5), holding an `ss`-like struct or plain variables, import into a law: state_space file
// whose law has the very matrices of the file (bit for bit); a missing variable, wrong dimensions
// and a continuous system are refused by name, and the command exits 2.
#include "tools/import_law.hpp"

#include <gtest/gtest.h>
#include <matio.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "controller/law.hpp"
#include "controller/state_space.hpp"
#include "plant/model.hpp"

namespace hddservo::tools {
namespace {

namespace fs = std::filesystem;
const std::string kPlantYaml = std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml";

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("hddservo_import_law_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

matvar_t* double_var(const char* name, const Eigen::MatrixXd& m) {
  size_t dims[2] = {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())};
  // MAT_F_DONT_COPY_DATA off: matio copies the column-major data.
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(m.data()), 0);
}

struct Source {
  Eigen::MatrixXd A, B, C, D;
  double Ts = 0.0;
};

// A random 3-state, 2-input, 2-output system with full-precision entries (17 digits matter).
Source random_source(double Ts) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Source s;
  s.A = Eigen::MatrixXd::NullaryExpr(3, 3, [&] { return 0.3 * u(rng); });
  s.B = Eigen::MatrixXd::NullaryExpr(3, 2, [&] { return u(rng); });
  s.C = Eigen::MatrixXd::NullaryExpr(2, 3, [&] { return u(rng) / 3.0; });
  s.D = Eigen::MatrixXd::NullaryExpr(2, 2, [&] { return u(rng) * 1e-3; });
  s.Ts = Ts;
  return s;
}

// As a struct variable `name` with fields A, B, C, D, Ts, or as plain variables prefix + A .. Ts.
void write_mat(const fs::path& path, mat_ft version, const Source& s, const std::string& name,
               bool as_struct, bool skip_d = false) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  ASSERT_NE(mat, nullptr) << path;
  const Eigen::MatrixXd ts = Eigen::MatrixXd::Constant(1, 1, s.Ts);
  const char* fields[] = {"A", "B", "C", "D", "Ts"};
  const Eigen::MatrixXd* parts[] = {&s.A, &s.B, &s.C, &s.D, &ts};
  if (as_struct) {
    size_t dims[2] = {1, 1};
    matvar_t* st = Mat_VarCreateStruct(name.c_str(), 2, dims, fields, 5);
    for (int i = 0; i < 5; ++i)
      Mat_VarSetStructFieldByName(st, fields[i], 0, double_var(fields[i], *parts[i]));
    ASSERT_EQ(Mat_VarWrite(mat, st, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(st);
  } else {
    for (int i = 0; i < 5; ++i) {
      if (skip_d && i == 3) continue;
      const std::string var = name + fields[i];
      matvar_t* v = double_var(var.c_str(), *parts[i]);
      ASSERT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
      Mat_VarFree(v);
    }
  }
  Mat_Close(mat);
}

std::string import_error(const fs::path& path, const std::string& var) {
  try {
    read_mat_law(path, var);
  } catch (const ImportError& e) {
    return e.what();
  }
  return "";
}

// v5 and v7.3, struct and plain variables: the imported matrices equal the source exactly, and the
// law file written from them loads (law: state_space on ieej_v1, whose sample time the source has)
// with the same matrices, every entry bit for bit.
TEST(ImportLaw, MatFilesImportExactlyAndLoadAsTheLaw) {
  auto model = plant::make_plant_model(Config::load_file(kPlantYaml));
  const controller::LawContext ctx(model->design_model());
  const Source src = random_source(ctx.plant.sample_time_s);
  int checked = 0;
  for (mat_ft version : {MAT_FT_MAT5, MAT_FT_MAT73}) {
    for (bool as_struct : {true, false}) {
      const fs::path path = scratch(std::string(version == MAT_FT_MAT5 ? "v5" : "v73") +
                                    (as_struct ? "_struct" : "_plain") + ".mat");
      write_mat(path, version, src, as_struct ? "K" : "K_", as_struct);
      const ImportedLaw law = read_mat_law(path, "K");
      EXPECT_EQ(law.A, src.A) << path;
      EXPECT_EQ(law.B, src.B) << path;
      EXPECT_EQ(law.C, src.C) << path;
      EXPECT_EQ(law.D, src.D) << path;
      EXPECT_EQ(law.Ts, src.Ts) << path;
      const std::string yaml = law_yaml(law, {"error", "measurement"}, false);
      auto built = controller::make_law(Config::parse(yaml, path.string() + ".yaml"), ctx);
      const auto* ss = dynamic_cast<const controller::StateSpaceLaw*>(built.get());
      ASSERT_NE(ss, nullptr);
      EXPECT_EQ(Eigen::MatrixXd(ss->params().A), src.A);
      EXPECT_EQ(Eigen::MatrixXd(ss->params().B), src.B);
      EXPECT_EQ(Eigen::MatrixXd(ss->params().C), src.C);
      EXPECT_EQ(Eigen::MatrixXd(ss->params().D), src.D);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4);
}

TEST(ImportLaw, RefusesAMissingVariableWrongDimensionsAndAContinuousSystem) {
  const Source src = random_source(3.7878787878787879e-05);
  const fs::path plain = scratch("plain.mat");
  write_mat(plain, MAT_FT_MAT5, src, "", false);
  EXPECT_EQ(import_error(plain, ""), "");
  std::string e = import_error(plain, "G");
  EXPECT_NE(e.find("no variable G"), std::string::npos) << e;
  EXPECT_NE(e.find(plain.string()), std::string::npos) << e;

  const fs::path no_d = scratch("no_d.mat");
  write_mat(no_d, MAT_FT_MAT5, src, "K_", false, /*skip_d=*/true);
  e = import_error(no_d, "K");
  EXPECT_NE(e.find("no variable K_D"), std::string::npos) << e;

  Source bad = src;
  bad.C = Eigen::MatrixXd::Ones(2, 4);  // 4 columns for 3 states
  const fs::path dims = scratch("dims.mat");
  write_mat(dims, MAT_FT_MAT5, bad, "K", true);
  e = import_error(dims, "K");
  EXPECT_NE(e.find("C: expected p x 3"), std::string::npos) << e;
  EXPECT_NE(e.find("2 x 4"), std::string::npos) << e;

  Source continuous = src;
  continuous.Ts = 0.0;
  const fs::path cont = scratch("continuous.mat");
  write_mat(cont, MAT_FT_MAT73, continuous, "K", true);
  e = import_error(cont, "K");
  EXPECT_NE(e.find("Ts = 0: a continuous system"), std::string::npos) << e;
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The command: exit 0 and the file written; exit 2 on each refusal (and on a missing file), nothing
// written.
TEST(ImportLaw, TheCommandExitsTwoOnEveryRefusal) {
  const std::string tool = std::string(HDD_BINARY_DIR) + "/tools/hddservo_import_law";
  const Source src = random_source(3.7878787878787879e-05);
  Source one_input = src;
  one_input.B = src.B.leftCols(1);
  one_input.D = src.D.leftCols(1);
  const fs::path good = scratch("good.mat");
  write_mat(good, MAT_FT_MAT5, one_input, "K", true);
  const fs::path out = scratch("good.yaml");
  EXPECT_EQ(run(tool + " " + good.string() + " --var K --out " + out.string() + " 2>/dev/null"), 0);
  EXPECT_TRUE(fs::exists(out));
  EXPECT_NE(Config::load_file(out).string("law"), "");
  Source continuous = one_input;
  continuous.Ts = 0.0;
  const fs::path cont = scratch("cont.mat");
  write_mat(cont, MAT_FT_MAT5, continuous, "K", true);
  const fs::path not_written = scratch("not_written.yaml");
  EXPECT_EQ(
      run(tool + " " + cont.string() + " --var K --out " + not_written.string() + " 2>/dev/null"),
      2);
  EXPECT_EQ(run(tool + " " + good.string() + " --var Missing --out " + not_written.string() +
                " 2>/dev/null"),
            2);
  EXPECT_EQ(run(tool + " " + scratch("absent.mat").string() + " --var K 2>/dev/null"), 2);
  EXPECT_EQ(run(tool + " " + good.string() + " --var K --inputs error,reference 2>/dev/null"),
            2);  // B has 1 column
  EXPECT_FALSE(fs::exists(not_written));
}

}  // namespace
}  // namespace hddservo::tools
