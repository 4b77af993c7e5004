#pragma once
// A fast simulator of the IEEJ benchmark's track-following loop for design studies: the same loop
// as `servo sim` (scenario::run_lockstep with plant::PlantEmulator and the ieej_baseline law),
// rebuilt for speed.
//
//  - Disturbances are drawn once, in blocks, by the scenario's own sources (plant/disturbance.hpp)
//  in the
//    order the emulator draws them (DisturbanceRecord): the same numbers bit for bit, shared by
//    every case of a batch (the benchmark runs all 30 variations under one disturbance record) and
//    reusable across runs. Each source draws its block at once (Disturbance::add_to): the Gaussians
//    by Rng::fill_gaussian (the polar method's candidates without branches, its divisions and
//    square roots vectorised), the nine flutter modes' recurrences side by side in vector lanes;
//    tested equal to next() call by call.
//  - The plant is the emulator's own sampled model (ZOH at Tu = Ts / n_u, input delay folded: one
//  state
//    holding the previous sub-sample's input, plant/linear_model.hpp) taken apart into its 2x2
//    modal blocks:
//      x_i <- A_i x_i + B0_i u_k + B1_i u_{k-1},   position = sum_i C_i x_i         (per
//      sub-sample)
//    instead of one dense (2M + 1)-square product.
//  - The law is ieej_baseline (controller/ieej_baseline.hpp): the compensator's state space at Ts
//  and the
//    filter chain as its 2nd-order sections at Tu, cascaded (v_j = c_j x_j + d_j v_{j-1}); with its
//    law file's runout_compensation (controller/runout_compensator.hpp), the same learning
//    (U1)-(U2) per lane, one learning filter for every lane (designed on the nominal plant), tables
//    [sector][lane].
//  - The cases run as one batch, struct of arrays over lanes (case c in lane c), so every operation
//  is a loop
//    over lanes the compiler vectorises (clones for AVX-512 and AVX2 picked at run time, compiled
//    without FMA contraction so every clone gives the same bits); a single case is the same code
//    with one lane. No trace is kept unless asked; the benchmark metrics are accumulated per sector
//    on the fly.
//  - Any other law (smc, fssmc, two_dof, ...) runs one case at a time: the same plant and
//  disturbance record,
//    the law driven through the controller and refgen nodes as run_lockstep drives them (its own
//    code, so its arithmetic is `servo sim`'s); only the plant and the disturbances are fast.
//
// Agreement (tests/scenario/ieej_batch_test.cpp):
//  - batch vs one case at a time: bit for bit (each lane performs exactly the single-lane
//  operations, in the
//    same order; no -ffast-math, no FMA contraction).
//  - fast vs `servo sim` (the unbatched path): the same disturbance numbers and the same matrices,
//  summed in
//    another order (2x2 blocks instead of Eigen's dense product; the notch sections cascaded
//    instead of their stacked 8-state model), so rounding differs: measured positions agree to
//    1e-12 track and the metrics to 1e-9 relative, in the test on the nominal case and on the
//    worst-conditioned case, and for the laws run through their nodes (smc, fssmc, fssmc_adaptive).
//    Measured over the full 1001 revolutions against `servo sim --cases all`: 2.2e-14 relative at
//    most (README, "A fast simulator").
//  - on-the-fly metrics vs monitor::pes_metrics on the same PES: RPE per sector is summed in the
//  same order
//    (equal); the per-sector variance uses sums of squares instead of pes_metrics' two passes, so
//    NRPE and total 3-sigma agree to 1e-9 relative.
#include <complex>
#include <cstdint>
#include <vector>

#include "monitor/pes_metrics.hpp"
#include "plant/disturbance.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

using scenario::ScenarioSpec;
using scenario::SeekSpec;
using scenario::Trace;

// What plant::PlantEmulator draws from its DisturbanceSet over `samples` samples: start() measures
// sample 0, each step() draws n_u input values (sub-samples of the period k -> k+1) and then
// measures sample k + 1.
struct DisturbanceRecord {
  int64_t samples = 0;
  int substeps = 1;
  std::vector<double>
      output;  // sum of the output sources at sample k, in the set's order [output unit]
  std::vector<double> sensor;  // sum of the sensor sources at sample k [output unit]
  std::vector<double>
      input;  // sum of the input sources at sub-sample k n_u + i, k < samples - 1 [input unit]
};
// Restarts `set` and draws the record.
DisturbanceRecord record_disturbances(plant::DisturbanceSet& set, int64_t samples, int substeps);

struct BatchOptions {
  bool keep_measured = false;  // keep y_k of every case (samples x cases doubles)
  double drop_s = 0.01;  // the benchmark's 10 ms, then whole revolutions (monitor/pes_metrics.hpp)
  // Threads for the cases of a law run case by case (not the batched ieej_baseline kernel, which is
  // one pass over its lanes). The cases are independent and each is computed by one thread start to
  // end, so the results do not depend on the count.
  int threads = 1;
};

struct BatchResult {
  std::vector<int> cases;
  std::vector<monitor::PesMetrics>
      metrics;  // per case, PES = y - 0 from sample 0 (track following at 0)
  std::vector<std::vector<double>> measured;  // per case, if kept
  // Run-out compensation with identified harmonics (controller/harmonic_identification.hpp): per
  // case, the final estimate PS_hat of each identified harmonic (in the law's order); empty
  // otherwise, and for a law run case by case.
  std::vector<std::vector<std::complex<double>>> identified_ps;
};

// The loop of an IEEJ track-following scenario (refgen step, no seeks, initial position 0) for a
// list of variation cases: batched for the ieej_baseline law, case by case for any other. Throws
// std::invalid_argument when the scenario is not of that kind or the sampled plant is not 2x2 block
// diagonal with one delay state.
class IeejBatch {
 public:
  IeejBatch(const ScenarioSpec& spec, const std::vector<int>& cases);
  ~IeejBatch();
  IeejBatch(const IeejBatch&) = delete;
  IeejBatch& operator=(const IeejBatch&) = delete;

  // The scenario's disturbance record (its seed and duration).
  DisturbanceRecord record() const;
  BatchResult run(const DisturbanceRecord& record, const BatchOptions& options = {}) const;
  int64_t samples() const { return samples_; }
  size_t lanes() const;

 private:
  struct Impl;
  Impl* impl_;
  ScenarioSpec spec_;
  int64_t samples_ = 0;
};

}  // namespace hddservo::experiments
