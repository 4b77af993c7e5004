// The run-out compensator's work per answer (controller/runout_compensator.hpp) for the shipped
// design of `ieej_follow_best.yaml` (inverse learning, N = 220 taps, h = 0), as a percentage of the
// scenario's sample period T (`pct_of_T`) and in nanoseconds (`ns`):
//   - `learn/gap:0`: one answered sample, (U1) and (U2) of one sector;
//   - `learn/gap:G`: the answer right after a gap of G samples (ControlInput::skipped = G), the
//     worst case of the gap path: what the answer after a controller miss or a plant stall adds;
//   - `law_update`: the whole law (the follower plus the compensator) for one answered sample.
// The answer must fit in T together with the transport and the wake-up, so the gap path's cost is
// what decides whether one late answer makes the next one late too.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include "controller/runout_compensator.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace hddservo;

const std::string kScenario =
    std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow_best.yaml";

struct Shipped {
  scenario::ScenarioSpec spec;
  scenario::ScenarioParts parts;
  const controller::RunoutCompensatedLaw* law = nullptr;
};

Shipped load_shipped() {
  Shipped s{scenario::load_scenario(kScenario), {}, nullptr};
  s.parts = scenario::build_parts(s.spec);
  s.law = dynamic_cast<const controller::RunoutCompensatedLaw*>(s.parts.law.get());
  return s;
}

// Each iteration is one answer after a gap of `state.range(0)` samples; the PES is a deterministic
// sequence of the size of the shipped run's (0.03 track).
void learn(benchmark::State& state) {
  const Shipped s = load_shipped();
  if (s.law == nullptr) {
    state.SkipWithError("ieej_follow_best.yaml has no run-out compensation");
    return;
  }
  controller::RunoutCompensator compensator(s.law->compensator().params());
  const int64_t gap = state.range(0);
  // A revolution answered first, so the error ring and the tables hold values.
  int64_t seq = 0;
  for (; seq < s.law->compensator().params().sectors; ++seq)
    compensator.learn(seq, 0.03 * ((seq * 37) % 11 - 5) / 5.0, 0);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    seq += gap;
    compensator.learn(seq, 0.03 * ((seq * 37) % 11 - 5) / 5.0, gap);
    ++seq;
    benchmark::DoNotOptimize(compensator.table().data());
  }
  const double per_answer_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
      static_cast<double>(state.iterations());
  state.counters["ns"] = per_answer_s * 1e9;
  state.counters["pct_of_T"] = 100.0 * per_answer_s / s.spec.sample_time_s;
}
BENCHMARK(learn)->ArgName("gap")->Arg(0)->Arg(1)->Arg(4)->Arg(32)->Arg(220)->Arg(10000);

void law_update(benchmark::State& state) {
  Shipped s = load_shipped();
  s.parts.law->reset(s.spec.initial_position);
  controller::ControlInput in;
  in.reference.position = in.reference.target = s.spec.initial_position;
  controller::ControlOutput out;
  int64_t k = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    in.seq = k;
    in.measured = s.spec.initial_position + 0.03 * ((k * 37) % 11 - 5) / 5.0;
    ++k;
    s.parts.law->update(in, out);
    benchmark::DoNotOptimize(out.u[0]);
  }
  const double per_sample_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
      static_cast<double>(state.iterations());
  state.counters["ns"] = per_sample_s * 1e9;
  state.counters["pct_of_T"] = 100.0 * per_sample_s / s.spec.sample_time_s;
}
BENCHMARK(law_update);

}  // namespace
