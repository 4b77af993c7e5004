#include "plant/cnf_vcm_model.hpp"

#include "plant/linear_model.hpp"

#include "plant/safety.hpp"

namespace hddservo::plant {

std::unique_ptr<PlantModel> make_cnf_st31276a(const Config& c) {
  c.expect_only(with_safety_keys({"model", "name", "sample_time_s", "control_substeps",
                                  "input_limit", "last_track", "acceleration_constant", "resonance",
                                  "rigid_body_only", "input_delay_s", "source"}));
  LinearPlantSpec s;
  s.info.input_unit = std::string("V");
  s.info.output_unit = std::string("um");
  s.info.name = c.string("name", "cnf_st31276a");
  s.info.sample_time_s = c.number("sample_time_s", Range{1e-7, 1.0});
  s.info.control_substeps = static_cast<int>(c.integer("control_substeps", 1, 1, 4));
  s.info.input_limit = c.number("input_limit", 0.0, Range::non_negative());
  s.info.last_track = c.number("last_track", 1e9, Range::positive());
  s.input_delay_s = c.number("input_delay_s", 0.0, Range::closed(0.0, 1e-2));
  // a = Kt / Ja, eq. (1): acceleration per volt [um/(s^2 V)].
  const double a = c.number("acceleration_constant", Range::positive());
  const bool rigid = c.boolean("rigid_body_only", false);
  if (rigid) {
    if (c.has("resonance"))
      c.fail("resonance", "not used with rigid_body_only: true (remove one of them)");
    s.continuous.A = Eigen::MatrixXd{{0.0, 1.0}, {0.0, 0.0}};
    s.continuous.B = Eigen::VectorXd{{0.0, a}};
    s.continuous.C = Eigen::RowVectorXd{{1.0, 0.0}};
    s.velocity_row = Eigen::RowVectorXd{{0.0, 1.0}};
    s.current_row = Eigen::RowVectorXd::Zero(2);
    s.rest_direction = Eigen::VectorXd{{1.0, 0.0}};
  } else {
    const Config r = c.at("resonance");
    r.expect_only({"wn_squared_rad2_s2", "two_zeta_wn_rad_s"});
    // Eq. (4)'s second-order factor s^2 + (2 zeta wn) s + wn^2, coefficients as printed.
    const double wn2 = r.number("wn_squared_rad2_s2", Range::positive());
    const double two_zeta_wn = r.number("two_zeta_wn_rad_s", Range::non_negative());
    s.continuous.A = Eigen::MatrixXd{{0.0, 1.0, 0.0, 0.0},
                                     {0.0, 0.0, a, 0.0},
                                     {0.0, 0.0, 0.0, 1.0},
                                     {0.0, 0.0, -wn2, -two_zeta_wn}};
    s.continuous.B = Eigen::VectorXd{{0.0, 0.0, 0.0, wn2}};
    s.continuous.C = Eigen::RowVectorXd{{1.0, 0.0, 0.0, 0.0}};
    s.velocity_row = Eigen::RowVectorXd{{0.0, 1.0, 0.0, 0.0}};
    s.current_row = Eigen::RowVectorXd::Zero(4);
    s.rest_direction = Eigen::VectorXd{{1.0, 0.0, 0.0, 0.0}};
  }
  s.current_feedthrough = 0.0;
  return std::make_unique<LinearPlantModel>(std::move(s));
}

}  // namespace hddservo::plant
