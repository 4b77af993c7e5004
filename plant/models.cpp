// The plant-model factory: one builder per `model:` value of a plant YAML.
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "common/discretize.hpp"

#include "plant/cnf_vcm_model.hpp"
#include "plant/ieej_model.hpp"
#include "plant/linear_model.hpp"
#include "plant/vcm_emf_model.hpp"

#include "plant/safety.hpp"

namespace hddservo::plant {
namespace {

PlantInfo read_common_info(const Config& c, const std::string& model) {
  PlantInfo info;
  info.name = c.string("name", model);
  info.sample_time_s = c.number("sample_time_s", Range{1e-7, 1.0});
  info.control_substeps = static_cast<int>(c.integer("control_substeps", 1, 1, 4));
  info.input_limit = c.number("input_limit", 0.0, Range::non_negative());
  info.last_track = c.number("last_track", 1e9, Range::positive());
  return info;
}

// The FSSMC paper's nominal model, its eqs. (1)-(2): y'' = kv ky u, with u the coil current [A],
// kv the acceleration constant [m/(s^2 A)] and ky the position-sensing gain [track/m].
std::unique_ptr<PlantModel> make_double_integrator(const Config& c) {
  c.expect_only(
      with_safety_keys({"model", "name", "sample_time_s", "control_substeps", "input_limit",
                        "last_track", "kv", "ky", "input_delay_s", "source"}));
  LinearPlantSpec s;
  s.info = read_common_info(c, "double_integrator");
  // Not `= "A"`: g++ 12 warns falsely on assigning a 1-char literal (-Wrestrict, GCC bug 105329).
  s.info.input_unit = std::string("A");
  s.info.output_unit = "track";
  const double kv = c.number("kv", Range::positive());
  const double ky = c.number("ky", Range::positive());
  s.input_delay_s = c.number("input_delay_s", 0.0, Range::closed(0.0, 1e-2));
  s.continuous.A = Eigen::MatrixXd{{0.0, 1.0}, {0.0, 0.0}};
  s.continuous.B = Eigen::VectorXd{{0.0, kv * ky}};
  s.continuous.C = Eigen::RowVectorXd{{1.0, 0.0}};
  s.velocity_row = Eigen::RowVectorXd{{0.0, 1.0}};
  s.current_row = Eigen::RowVectorXd::Zero(2);
  s.current_feedthrough = 1.0;
  s.rest_direction = Eigen::VectorXd{{1.0, 0.0}};
  return std::make_unique<LinearPlantModel>(std::move(s));
}

}  // namespace

PlantModelKind plant_model_kind(const Config& c) {
  return c.enumerated("model", plant_model_names());
}

std::unique_ptr<PlantModel> make_plant_model(const Config& c) {
  const PlantModelKind model = plant_model_kind(c);
  try {
    switch (model) {
      case PlantModelKind::double_integrator:
        return make_double_integrator(c);
      case PlantModelKind::vcm_emf:
        return make_vcm_emf(c);
      case PlantModelKind::ieej_v1:
      case PlantModelKind::ieej_v2:
        return make_ieej_v1(c);
      case PlantModelKind::cnf_st31276a:
        return make_cnf_st31276a(c);
    }
  } catch (const std::invalid_argument& e) {
    c.fail(std::string("cannot build the model: ") + e.what());
  }
  c.fail("model", "no builder for \"" + std::string(plant_model_names().name(model)) + "\"");
}

}  // namespace hddservo::plant
