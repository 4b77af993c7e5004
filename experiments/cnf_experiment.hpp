#pragma once
// `servo reproduce cnf`: the CNF paper (Venkataramanan, Peng, Chen & Lee, IEEE TCST 2003)
// reproduced.
//   - Table I: PTOS (45)-(46) and CNF (41)-(44), seeks of 100 and 300 um on the 4th-order model
//     (4) at 10 kHz with the velocity estimator (47); settling time as Sec. V defines it (from the
//     seek command until |y - r| stays within 0.2 um for 100 um, 0.5 um for 300 um), overshoot and
//     peak |u|; our table beside the paper's. Variants: full-state feedback, and CNF with gains
//     from our Sec. IV design procedure.
//   - the printed gains against the design procedure (F, W, P, B'P(A + BF), beta, rho*);
//   - plots of y / r, u and rho over time like Figs. 4-5 (SVG);
//   - beyond the paper: a seek-length sweep 1 .. 1000 um, PTOS against CNF with scheduled gains,
//     and the same on ieej_v1 in seek mode (mode 1 a rigid body).
// Every run goes through scenario::run_lockstep (the same math as the real-time trio).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "monitor/seek_metrics.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

using scenario::ScenarioSpec;
using scenario::SeekSpec;
using scenario::Trace;

struct LawSeekOptions {
  double band = 0.2;              // settle band [output unit]
  double window_s = 0.03;         // metrics window after the seek command [s]
  int64_t start_seq = 10;         // sample of the seek command
  double initial_position = 0.0;  // [output unit]
  bool full_state =
      false;  // PTOS / CNF fed back the plant's true (y, v) instead of y and the estimator
  std::optional<Config> disturbances;
  uint64_t seed = 1;
};

struct LawSeekResult {
  std::string law;
  double seek_length = 0.0;  // [output unit]
  double band = 0.0;
  monitor::SeekMetrics metrics;
  Trace trace;
  std::vector<double>
      rho;  // CNF's rho(r, y) per sample (eq. (39), as the law computed it); empty for other laws
  double beta = 0.0;  // CNF: beta of the gains the seek used
  int64_t start_seq = 0;
};

// One seek from rest at initial_position to initial_position + seek_length with a step planner.
LawSeekResult run_law_seek(const Config& plant_config, const Config& law_config, double seek_length,
                           const LawSeekOptions& options);

// The settle band of the sweeps: 0.2 % of the seek length (the paper's 0.2 um at 100 um), at least
// 0.01.
double sweep_band(double seek_length);

// Runs everything above; `repo_dir` holds config/; writes DIR/reproduce_cnf.json and the SVGs;
// returns the JSON.
nlohmann::json run_cnf_experiment(const std::string& repo_dir, const std::string& out_dir,
                                  std::ostream& log);

}  // namespace hddservo::experiments
