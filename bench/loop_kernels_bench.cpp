// The per-sample work of the real-time loop, for each paper's scenario: one plant-emulator step
// (model, disturbances, saturation) plus one control-law update, as a percentage of that scenario's
// sample period T (`pct_of_T`), measured in this run. The rest of T is what wake-up latency and
// transport may use (cyclictest and the integration runs measure those).
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include "scenario/scenario.hpp"

namespace {

using namespace hddservo;

void loop_kernel(benchmark::State& state, const std::string& scenario_file) {
  const scenario::ScenarioSpec spec =
      scenario::load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/" + scenario_file);
  scenario::ScenarioParts parts = scenario::build_parts(spec);
  const plant::PlantSample* s = &parts.plant->start(spec.initial_position);
  parts.law->reset(spec.initial_position);
  controller::ControlInput in;
  in.reference.position = in.reference.target = spec.initial_position;
  controller::ControlOutput out;
  int64_t k = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    in.seq = k++;
    in.measured = s->measured;
    parts.law->update(in, out);
    s = &parts.plant->step(&out);
    benchmark::DoNotOptimize(s->measured);
  }
  const double per_sample_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
      static_cast<double>(state.iterations());
  state.counters["T_us"] = spec.sample_time_s * 1e6;
  state.counters["pct_of_T"] = 100.0 * per_sample_s / spec.sample_time_s;
}

BENCHMARK_CAPTURE(loop_kernel, demo_pd_lead, std::string("demo.yaml"));
BENCHMARK_CAPTURE(loop_kernel, ieej_baseline_all_disturbances, std::string("ieej_follow.yaml"));
BENCHMARK_CAPTURE(loop_kernel, cnf_seek, std::string("cnf_seek.yaml"));
BENCHMARK_CAPTURE(loop_kernel, fssmc_follow, std::string("fssmc_follow.yaml"));
BENCHMARK_CAPTURE(loop_kernel, shim_two_dof, std::string("shim_seek.yaml"));
BENCHMARK_CAPTURE(loop_kernel, shim_two_dof_ieej, std::string("shim_seek_ieej.yaml"));

}  // namespace
