// The fast IEEJ simulator (experiments/ieej_batch.hpp) against today's path (scenario::run_lockstep
// with the plant emulator and the ieej_baseline law, no trace file) on
// config/scenarios/ieej_follow.yaml, 1 s (26,400 samples) per case. items_per_second: samples (one
// case) or case-samples (the 30-case batch). `ratio_vs_today`: this benchmark's samples per second
// over today's path's, both measured in this run (today's path: the fastest of 3 rounds of one
// case, so load on the machine does not inflate the ratio). Targets for design studies, with the
// disturbances drawn in each run (a new seed each time): >= 4 M samples/s for one case, >= 40 M
// case-samples/s for the batch; `of_target` is the rate over the target.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>

#include "experiments/ieej_batch.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace hddservo;
using namespace hddservo::scenario;
using namespace hddservo::experiments;

constexpr double kDurationS = 1.0;

// CPU time of this thread [s]: the machine is shared, so rates are per CPU second of the one core
// used.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ScenarioSpec spec(int c = 0) {
  Overrides o;
  o.duration_s = kDurationS;
  if (c > 0) o.variation_case = c;
  return load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml", o);
}

std::vector<int> all_cases() {
  std::vector<int> v;
  for (int c = 1; c <= 30; ++c) v.push_back(c);
  return v;
}

// Today's path, one case: build the parts and run the lockstep loop (what `servo sim` does before
// its summary), samples per second.
double today_samples_per_s() {
  static const double rate = [] {
    const ScenarioSpec s = spec(1);
    double best = 1e300;
    for (int round = 0; round < 3; ++round) {
      const double t0 = thread_cpu_s();
      ScenarioParts parts = build_parts(s);
      const Trace t = run_lockstep(*parts.plant, *parts.law, *parts.planner, s.initial_position,
                                   s.seeks, s.samples());
      benchmark::DoNotOptimize(t.measured.back());
      best = std::min(best, thread_cpu_s() - t0);
    }
    return static_cast<double>(s.samples()) / best;
  }();
  return rate;
}

// items/s for Google Benchmark, and the ratio to today's path from the same clock (this thread's
// CPU time around the loop, as today_samples_per_s measures). `target_per_s` > 0: also `of_target`,
// the rate over the target (>= 1: met).
void report(benchmark::State& state, int64_t items_per_iteration, double t0,
            double target_per_s = 0.0) {
  const double wall = thread_cpu_s() - t0;
  state.SetItemsProcessed(state.iterations() * items_per_iteration);
  const double rate =
      static_cast<double>(state.iterations()) * static_cast<double>(items_per_iteration) / wall;
  state.counters["Msamples_per_s"] = rate / 1e6;
  state.counters["ratio_vs_today"] = rate / today_samples_per_s();
  if (target_per_s > 0.0) state.counters["of_target"] = rate / target_per_s;
}

constexpr double kOneCaseTarget = 4e6;  // samples/s, disturbances drawn each run
constexpr double kBatchTarget = 40e6;   // case-samples/s, the 30 cases, disturbances drawn each run

void BM_IeejToday_OneCase(benchmark::State& state) {
  const ScenarioSpec s = spec(1);
  const double t0 = thread_cpu_s();
  for (auto _ : state) {
    ScenarioParts parts = build_parts(s);
    const Trace t = run_lockstep(*parts.plant, *parts.law, *parts.planner, s.initial_position,
                                 s.seeks, s.samples());
    benchmark::DoNotOptimize(t.measured.back());
  }
  report(state, s.samples(), t0);
}

// One case, disturbances recorded in each iteration (a run with a new seed).
void BM_IeejFast_OneCase_WithDisturbances(benchmark::State& state) {
  const IeejBatch b(spec(), {1});
  const double t0 = thread_cpu_s();
  for (auto _ : state) {
    const DisturbanceRecord d = b.record();
    benchmark::DoNotOptimize(b.run(d).metrics[0].nrpe_3sigma);
  }
  report(state, b.samples(), t0, kOneCaseTarget);
}

// The disturbance record alone (what "disturbances drawn each run" adds to a run): samples per
// second.
void BM_IeejFast_DisturbanceRecord(benchmark::State& state) {
  const IeejBatch b(spec(), {1});
  const double t0 = thread_cpu_s();
  for (auto _ : state) benchmark::DoNotOptimize(b.record().output.back());
  report(state, b.samples(), t0);
}

// One case, loop only (the disturbance record reused: design studies rerun one seed).
void BM_IeejFast_OneCase(benchmark::State& state) {
  const IeejBatch b(spec(), {1});
  const DisturbanceRecord d = b.record();
  const double t0 = thread_cpu_s();
  for (auto _ : state) benchmark::DoNotOptimize(b.run(d).metrics[0].nrpe_3sigma);
  report(state, b.samples(), t0);
}

// The 30 cases as one batch, disturbances recorded once per iteration (shared by the cases).
void BM_IeejFast_Batch30_WithDisturbances(benchmark::State& state) {
  const IeejBatch b(spec(), all_cases());
  const double t0 = thread_cpu_s();
  for (auto _ : state) {
    const DisturbanceRecord d = b.record();
    benchmark::DoNotOptimize(b.run(d).metrics[29].nrpe_3sigma);
  }
  report(state, 30 * b.samples(), t0, kBatchTarget);
}

void BM_IeejFast_Batch30(benchmark::State& state) {
  const IeejBatch b(spec(), all_cases());
  const DisturbanceRecord d = b.record();
  const double t0 = thread_cpu_s();
  for (auto _ : state) benchmark::DoNotOptimize(b.run(d).metrics[29].nrpe_3sigma);
  report(state, 30 * b.samples(), t0);
}

}  // namespace

BENCHMARK(BM_IeejToday_OneCase)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IeejFast_OneCase_WithDisturbances)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IeejFast_OneCase)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IeejFast_DisturbanceRecord)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IeejFast_Batch30_WithDisturbances)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IeejFast_Batch30)->Unit(benchmark::kMillisecond);
