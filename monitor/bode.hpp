#pragma once
// Bode plots of a plant: the continuous model (with its input delay, e^{-jw Td}) and the discrete
// model the emulator runs (its sub-sample linear model at Tu = T / n_u, which includes the ZOH and
// the delay folded into the state), magnitude [dB] and phase [deg] against frequency [Hz] on one
// SVG. Not real-time code.
#include <string>
#include <vector>

#include "common/linalg.hpp"
#include "plant/model.hpp"

namespace hddservo::monitor {

struct BodeData {
  std::vector<double> frequency_hz;  // log-spaced, f_lo .. just below the Tu Nyquist
  std::vector<double> continuous_db, continuous_deg;  // empty when no continuous model was given
  std::vector<double> discrete_db, discrete_deg;      // phases unwrapped along frequency
};

// `continuous` may be null (then only the discrete curve). `points` >= 2, 0 < f_lo_hz < Nyquist of
// Tu.
BodeData bode_data(const plant::PlantModel& model, const ContinuousStateSpace* continuous,
                   double continuous_delay_s = 0.0, int points = 600, double f_lo_hz = 10.0);

// Writes the two-panel SVG (common/plot.hpp). Throws std::runtime_error naming the file on failure.
void write_bode_plot(const std::string& path, const plant::PlantModel& model,
                     const ContinuousStateSpace* continuous, double continuous_delay_s = 0.0);

// Unwraps a phase sequence [rad] so consecutive entries differ by less than pi.
std::vector<double> unwrap_phase(const std::vector<double>& phase_rad);

}  // namespace hddservo::monitor
