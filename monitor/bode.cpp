#include "monitor/bode.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "common/discretize.hpp"
#include "common/plot.hpp"

namespace hddservo::monitor {

std::vector<double> unwrap_phase(const std::vector<double>& phase) {
  std::vector<double> out(phase);
  const double two_pi = 2.0 * std::numbers::pi;
  for (size_t i = 1; i < out.size(); ++i) {
    double d = out[i] - out[i - 1];
    d -= two_pi * std::round(d / two_pi);  // nearest branch
    out[i] = out[i - 1] + d;
  }
  return out;
}

BodeData bode_data(const plant::PlantModel& model, const ContinuousStateSpace* continuous,
                   double delay_s, int points, double f_lo) {
  const DiscreteStateSpace d = model.linear_model();
  const double nyquist = 0.5 / d.sample_time_s;
  if (points < 2) throw std::invalid_argument("bode: need at least 2 points");
  if (!(f_lo > 0.0 && f_lo < nyquist))
    throw std::invalid_argument("bode: f_lo must lie in (0, Nyquist)");
  const double f_hi =
      0.999 * nyquist;  // e^{jwT} = -1 exactly is avoided (a real pole/zero may sit there)
  BodeData b;
  std::vector<double> pc, pd;
  for (int i = 0; i < points; ++i) {
    const double f = f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / (points - 1));
    const double w = 2.0 * std::numbers::pi * f;
    b.frequency_hz.push_back(f);
    const std::complex<double> gd = freqresp(d, w);
    b.discrete_db.push_back(20.0 * std::log10(std::abs(gd)));
    pd.push_back(std::arg(gd));
    if (continuous != nullptr) {
      // P(jw) e^{-jw Td}: the delay's phase is added after unwrapping the rational part.
      const std::complex<double> gc = freqresp(*continuous, w);
      b.continuous_db.push_back(20.0 * std::log10(std::abs(gc)));
      pc.push_back(std::arg(gc));
    }
  }
  const double deg = 180.0 / std::numbers::pi;
  for (double p : unwrap_phase(pd)) b.discrete_deg.push_back(p * deg);
  const std::vector<double> uc = unwrap_phase(pc);
  for (size_t i = 0; i < uc.size(); ++i)
    b.continuous_deg.push_back((uc[i] - 2.0 * std::numbers::pi * b.frequency_hz[i] * delay_s) *
                               deg);
  return b;
}

void write_bode_plot(const std::string& path, const plant::PlantModel& model,
                     const ContinuousStateSpace* continuous, double delay_s) {
  const BodeData b = bode_data(model, continuous, delay_s);
  const plant::PlantInfo& info = model.info();
  const std::string unit = info.output_unit + "/" + info.input_unit;
  PlotSpec mag{"magnitude", "frequency [Hz]", "|P| [dB " + unit + "]", true, false, {}};
  PlotSpec ph{"phase", "frequency [Hz]", "phase [deg]", true, false, {}};
  if (continuous != nullptr) {
    mag.series.push_back({"continuous, e^(-s Td)", b.frequency_hz, b.continuous_db});
    ph.series.push_back({"continuous, e^(-s Td)", b.frequency_hz, b.continuous_deg});
  }
  mag.series.push_back({"discrete (ZOH)", b.frequency_hz, b.discrete_db});
  ph.series.push_back({"discrete (ZOH)", b.frequency_hz, b.discrete_deg});
  write_svg_panels(path, "Bode: " + info.name, {mag, ph});
}

}  // namespace hddservo::monitor
