// law: plugin (controller/law_plugin.hpp): the example plugin (examples/pd_lead_plugin) answers as
// pd_lead, bit for bit, predictions and gaps included; a library without the entry point, or built
// against another interface version, is refused at the `library` key naming the file and what was
// expected; a plugin's parameter error is refused at `params`; the allocations a plugin makes in
// update() are counted.
#include "controller/law_plugin.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "common/rt_loop.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {
namespace {

const std::string kBin = HDD_BINARY_DIR;
const std::string kExample = kBin + "/examples/pd_lead_plugin/libpd_lead_plugin.so";
const std::string kSkeletonPlant =
    std::string(HDD_SOURCE_DIR) + "/config/plants/skeleton_double_integrator.yaml";

std::unique_ptr<plant::PlantModel> skeleton() {
  return plant::make_plant_model(Config::load_file(kSkeletonPlant));
}

std::string plugin_yaml(const std::string& library, const std::string& params) {
  return "law: plugin\nlibrary: " + library + "\n" +
         (params.empty() ? "" : "params: " + params + "\n");
}
const std::string kDesign =
    "{bandwidth_hz: 300, damping: 0.8, acceleration_constant: 3.7449e9, derivative_filter_hz: "
    "1500}";

std::string load_error(const std::string& text, const LawContext& ctx) {
  try {
    make_law(Config::parse(text, "my_plugin.yaml"), ctx);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// 20,000 samples of random measurements, seeks of the reference, references ahead and stalls of 1
// to 12 samples: every sub-sample input and every prediction equal bit for bit.
TEST(LawPlugin, TheExamplePluginAnswersAsPdLeadBitForBit) {
  auto model = skeleton();
  const LawContext ctx(model->design_model());
  auto builtin = make_law(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/controllers/pd_lead_skeleton.yaml"),
      ctx);
  auto plugin = make_law(Config::parse(plugin_yaml(kExample, kDesign), "pd.yaml"), ctx);
  EXPECT_EQ(plugin->name(), "plugin:pd_lead_plugin");
  builtin->reset(1000.0);
  plugin->reset(1000.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_int_distribution<int> gap(1, 12);
  double y = 1000.0;
  int predictions = 0;
  for (int k = 0; k < 20000; ++k) {
    Reference ahead[kMaxAhead];
    ControlInput in;
    in.seq = k;
    y += noise(rng);
    in.measured = y;
    in.reference.position = (k / 3000) % 2 ? 1200.0 : 1000.0;
    in.reference.feedforward = k % 3000 < 20 ? 0.01 : 0.0;
    for (int h = 0; h < kMaxAhead; ++h) ahead[h] = in.reference;
    in.ahead = ahead;
    in.ahead_count = k % 5;
    in.skipped = k % 211 == 0 && k > 0 ? gap(rng) : 0;
    ControlOutput a, b;
    ASSERT_EQ(builtin->update(in, a), plugin->update(in, b));
    ASSERT_EQ(a.n_u, b.n_u);
    ASSERT_EQ(a.n_ahead, b.n_ahead);
    ASSERT_EQ(std::memcmp(a.u, b.u, sizeof a.u), 0) << "k = " << k;
    ASSERT_EQ(std::memcmp(a.u_ahead, b.u_ahead, sizeof a.u_ahead), 0) << "k = " << k;
    ASSERT_EQ(a.saturated, b.saturated);
    predictions += b.n_ahead;
  }
  EXPECT_EQ(predictions, 20000 * kMaxAhead);
  EXPECT_EQ(dynamic_cast<const PluginLaw&>(*plugin).allocations(), 0);
}

TEST(LawPlugin, ALibraryWithoutTheEntryPointIsRefused) {
  auto model = skeleton();
  const LawContext ctx(model->design_model());
  const std::string lib = kBin + "/tests/libtest_no_entry_plugin.so";
  const std::string e = load_error(plugin_yaml(lib, ""), ctx);
  EXPECT_NE(e.find("my_plugin.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find(lib), std::string::npos) << e;
  EXPECT_NE(e.find("no symbol hddservo_law_plugin_entry"), std::string::npos) << e;
}

TEST(LawPlugin, APluginBuiltAgainstAnotherInterfaceVersionIsRefused) {
  auto model = skeleton();
  const LawContext ctx(model->design_model());
  const std::string lib = kBin + "/tests/libtest_other_version_plugin.so";
  const std::string e = load_error(plugin_yaml(lib, ""), ctx);
  EXPECT_NE(e.find("my_plugin.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find(lib), std::string::npos) << e;
  EXPECT_NE(
      e.find("version 99, expected version " + std::to_string(HDDSERVO_LAW_PLUGIN_API_VERSION)),
      std::string::npos)
      << e;
}

TEST(LawPlugin, MissingLibraryAndBadParamsAreRefused) {
  auto model = skeleton();
  const LawContext ctx(model->design_model());
  std::string e = load_error(plugin_yaml(kBin + "/nowhere/libabsent.so", ""), ctx);
  EXPECT_NE(e.find("my_plugin.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
  e = load_error(plugin_yaml(kExample, "{kp: 0.1, kd: 1e-5, kq: 3}"), ctx);
  EXPECT_NE(e.find("my_plugin.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown parameter \"kq\""), std::string::npos) << e;
  e = load_error(plugin_yaml(kExample, "{kp: 0.1}"), ctx);
  EXPECT_NE(e.find("expected kp and kd"), std::string::npos) << e;
  e = load_error(plugin_yaml(kExample, "{kp: .nan, kd: 1e-5}"), ctx);
  EXPECT_NE(e.find("my_plugin.yaml:3"), std::string::npos) << e;
}

// The adapter counts a plugin's allocations in update(), and the failure text names the plugin and
// its file.
TEST(LawPlugin, AnAllocatingPluginIsCaughtByName) {
  auto model = skeleton();
  const LawContext ctx(model->design_model());
  const std::string lib = kBin + "/tests/libtest_allocating_plugin.so";
  auto law = make_law(Config::parse(plugin_yaml(lib, ""), "alloc.yaml"), ctx);
  EXPECT_EQ(plugin_allocation_failure(*law), "");
  ControlInput in;
  ControlOutput out;
  for (int k = 0; k < 10; ++k) {
    in.seq = k;
    ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
  }
  const auto& p = dynamic_cast<const PluginLaw&>(*law);
  EXPECT_EQ(p.allocating_updates(), 10);
  EXPECT_GE(p.allocations(), 10);
  const std::string why = plugin_allocation_failure(*law);
  EXPECT_NE(why.find("plugin:allocating_plugin"), std::string::npos) << why;
  EXPECT_NE(why.find(lib), std::string::npos) << why;
  // On a thread the loop has armed, the plugin's share is counted and the loop's own count keeps
  // it.
  alloc_counter::arm_this_thread();
  (void)law->update(in, out);
  const int64_t loop_count = alloc_counter::this_thread_count();
  EXPECT_TRUE(alloc_counter::armed_this_thread());
  alloc_counter::disarm_this_thread();
  EXPECT_GE(loop_count, 1);
  EXPECT_EQ(p.allocating_updates(), 11);
}

}  // namespace
}  // namespace hddservo::controller
