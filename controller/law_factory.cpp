// The control-law factory: one line per `law:` value of a controller YAML.
#include "controller/law.hpp"
#include "controller/pd_lead.hpp"

namespace hddservo::controller {

std::unique_ptr<ControlLaw> make_law(const Config& c, const LawContext& ctx) {
  const std::string law = c.choice("law", {"pd_lead"});
  if (law == "pd_lead") return std::make_unique<PdLeadLaw>(load_pd_lead(c, ctx.plant));
  c.fail("law", "no builder for \"" + law + "\"");
}

}  // namespace hddservo::controller
