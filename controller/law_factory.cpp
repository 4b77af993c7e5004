// The control-law factory: one line per `law:` value of a controller YAML.
#include "controller/ieej_baseline.hpp"
#include "controller/cnf.hpp"
#include "controller/law.hpp"
#include "controller/law_plugin.hpp"
#include "controller/ptos.hpp"
#include "controller/pd_lead.hpp"
#include "controller/two_dof.hpp"
#include "controller/fssmc.hpp"
#include "controller/smc.hpp"
#include "controller/state_space.hpp"

namespace hddservo::controller {

const EnumNames<LawKind>& law_kind_names() {
  static const EnumNames<LawKind> names{{LawKind::pd_lead, "pd_lead"}, {LawKind::ieej_baseline, "ieej_baseline"},
                                        {LawKind::smc, "smc"},         {LawKind::fssmc, "fssmc"},
                                        {LawKind::ptos, "ptos"},       {LawKind::cnf, "cnf"},
                                        {LawKind::two_dof, "two_dof"}, {LawKind::state_space, "state_space"},
                                        {LawKind::plugin, "plugin"}};
  return names;
}

LawKind law_kind(const Config& c) { return c.enumerated("law", law_kind_names()); }

std::unique_ptr<ControlLaw> make_law(const Config& c, const LawContext& ctx) {
  switch (law_kind(c)) {
    case LawKind::pd_lead: return std::make_unique<PdLeadLaw>(load_pd_lead(c, ctx));
    case LawKind::two_dof: return std::make_unique<TwoDofLaw>(load_two_dof(c, ctx));
    case LawKind::ieej_baseline: return std::make_unique<IeejBaselineLaw>(load_ieej_baseline(c, ctx.plant), &ctx.model.discrete);
    case LawKind::smc: return make_smc(c, ctx);
    case LawKind::fssmc: return make_fssmc(c, ctx);
    case LawKind::ptos: return std::make_unique<PtosLaw>(load_ptos(c, ctx));
    case LawKind::cnf: return std::make_unique<CnfLaw>(load_cnf(c, ctx));
    case LawKind::state_space: return std::make_unique<StateSpaceLaw>(load_state_space(c, ctx));
    case LawKind::plugin: return make_plugin_law(c, ctx);
  }
  c.fail("law", "no builder for it");
}

}  // namespace hddservo::controller
