#include "plant/vcm_emf_model.hpp"

#include "plant/safety.hpp"

namespace hddservo::plant {

ContinuousStateSpace vcm_emf_continuous(const VcmEmfParams& p) {
  const double Ts = p.sample_time_s;
  const double scale = p.arm_length_m * p.tracks_per_m * Ts;  // Ra TPI Ts [track s / (rad sample)]
  const double R = p.coil_resistance_ohm + p.sense_resistance_ohm;
  const double L = p.inductance_h;
  ContinuousStateSpace s;
  // eq. (1), Shim & Morris.
  s.A = Eigen::MatrixXd{{0.0, 1.0 / Ts, 0.0},
                        {0.0, 0.0, p.torque_constant_nm_per_a * scale / p.inertia_kg_m2},
                        {0.0, -p.back_emf_v_s_per_rad / (L * scale), -R / L}};
  s.B = Eigen::VectorXd{{0.0, 0.0, 1.0 / L}};
  s.C = Eigen::RowVectorXd{{1.0, 0.0, 0.0}};
  s.D = 0.0;
  return s;
}

std::unique_ptr<PlantModel> make_vcm_emf(const Config& c) {
  c.expect_only(
      with_safety_keys({"model", "name", "sample_time_s", "control_substeps", "input_limit",
                        "last_track", "inertia_kg_m2", "torque_constant_nm_per_a",
                        "back_emf_v_s_per_rad", "inductance_h", "coil_resistance_ohm",
                        "sense_resistance_ohm", "arm_length_m", "tpi", "input_delay_s", "source"}));
  LinearPlantSpec s;
  s.info.name = c.string("name", "vcm_emf");
  s.info.sample_time_s = c.number("sample_time_s", Range{1e-7, 1.0});
  s.info.control_substeps = static_cast<int>(c.integer("control_substeps", 1, 1, 4));
  // The amplifier saturates at its supply: a voltage-driven model always has one.
  s.info.input_limit = c.number("input_limit", Range{0.0, 1000.0, true});
  s.info.last_track = c.number("last_track", 1e9, Range::positive());
  // Not `= "V"`: g++ 12 warns falsely on assigning a 1-char literal (-Wrestrict, GCC bug 105329).
  s.info.input_unit = std::string("V");
  s.info.output_unit = "track";
  VcmEmfParams p;
  p.inertia_kg_m2 = c.number("inertia_kg_m2", Range::positive());
  p.torque_constant_nm_per_a = c.number("torque_constant_nm_per_a", Range::positive());
  p.back_emf_v_s_per_rad = c.number("back_emf_v_s_per_rad", Range::non_negative());
  p.inductance_h = c.number("inductance_h", Range{0.0, 1.0, true});
  p.coil_resistance_ohm = c.number("coil_resistance_ohm", Range{0.0, 1e3, true});
  p.sense_resistance_ohm = c.number("sense_resistance_ohm", 0.0, Range::closed(0.0, 1e3));
  p.arm_length_m = c.number("arm_length_m", Range{0.0, 1.0, true});
  p.tracks_per_m = c.number("tpi", Range{0.0, 1e8, true}) / 0.0254;  // track/inch -> track/m
  p.sample_time_s = s.info.sample_time_s;
  s.input_delay_s = c.number("input_delay_s", 0.0, Range::closed(0.0, 1e-2));
  s.continuous = vcm_emf_continuous(p);
  s.velocity_row =
      Eigen::RowVectorXd{{0.0, 1.0 / p.sample_time_s, 0.0}};  // [track/s] from [track/sample]
  s.current_row = Eigen::RowVectorXd{{0.0, 0.0, 1.0}};
  s.current_feedthrough = 0.0;
  s.rest_direction = Eigen::VectorXd{{1.0, 0.0, 0.0}};
  return std::make_unique<LinearPlantModel>(std::move(s));
}

}  // namespace hddservo::plant
