// Section IV of Shim & Morris: solving eq. (6)/(9) with the convolution table (block sums, O(1) per
// stage) against the naive recursion of eq. (3) over the seek length (O(k_f) per solve). Each
// benchmark solves the same timings; `ratio` on the table benchmark = naive time / table time for
// the same seek.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "plant/model.hpp"
#include "refgen/shim_morris.hpp"

namespace {

using namespace hddservo;

struct Setup {
  std::unique_ptr<plant::PlantModel> plant;
  std::unique_ptr<refgen::SeekPlanner> base;
  const refgen::ShimMorrisPlanner* shim = nullptr;
  Setup() {
    plant = plant::make_plant_model(Config::load_file("config/plants/vcm_emf.yaml"));
    base = refgen::make_planner(
        Config::parse("{profile: shim, velocity_limit_track_per_s: 5.9055e6, voltage_limit_v: 11}",
                      "bench"),
        plant->design_model());
    shim = dynamic_cast<const refgen::ShimMorrisPlanner*>(base.get());
  }
};

Setup& setup() {
  static Setup s;
  return s;
}

// Timings of the 1000-track (four-stage, k_f = 34) and 10000-track (five-stage, k_f = 81) seeks.
refgen::SeekTiming timing_for(int64_t len) {
  return len <= 1000 ? refgen::SeekTiming{4, 0, 10, 21, 34} : refgen::SeekTiming{5, 24, 46, 68, 81};
}

double seconds_per_solve(bool table, int64_t len, int reps) {
  const auto& P = *setup().shim;
  const refgen::SeekTiming t = timing_for(len);
  double sink = 0.0;
  double best = 1e300;  // fastest of 7 rounds: robust to other load on the machine
  for (int round = 0; round < 7; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reps; ++i) {
      const refgen::SeekSolution s = table ? P.solve(static_cast<double>(len), t, {})
                                           : P.solve_by_recursion(static_cast<double>(len), t, {});
      sink += s.u_max;
    }
    best = std::min(
        best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps);
  }
  benchmark::DoNotOptimize(sink);
  return best;
}

void BM_ShimSolveTable(benchmark::State& state) {
  const auto& P = *setup().shim;
  const int64_t len = state.range(0);
  const refgen::SeekTiming t = timing_for(len);
  for (auto _ : state) benchmark::DoNotOptimize(P.solve(static_cast<double>(len), t, {}));
  state.counters["ratio"] =
      seconds_per_solve(false, len, 3000) / seconds_per_solve(true, len, 3000);
}
void BM_ShimSolveNaiveRecursion(benchmark::State& state) {
  const auto& P = *setup().shim;
  const int64_t len = state.range(0);
  const refgen::SeekTiming t = timing_for(len);
  for (auto _ : state)
    benchmark::DoNotOptimize(P.solve_by_recursion(static_cast<double>(len), t, {}));
}
BENCHMARK(BM_ShimSolveTable)->Arg(1000)->Arg(10000);
BENCHMARK(BM_ShimSolveNaiveRecursion)->Arg(1000)->Arg(10000);

// The whole seek-time search (what plan() costs on the refgen's non-real-time side).
void BM_ShimSearch(benchmark::State& state) {
  const auto& P = *setup().shim;
  for (auto _ : state) benchmark::DoNotOptimize(P.search(static_cast<double>(state.range(0)), {}));
}
BENCHMARK(BM_ShimSearch)->Arg(100)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
