// The control-law factory: one line per `law:` value of a controller YAML.
#include "controller/cnf.hpp"
#include "controller/fssmc.hpp"
#include "controller/ieej_baseline.hpp"
#include "controller/law.hpp"
#include "controller/law_plugin.hpp"
#include "controller/pd_lead.hpp"
#include "controller/ptos.hpp"
#include "controller/runout_compensator.hpp"
#include "controller/smc.hpp"
#include "controller/state_space.hpp"
#include "controller/two_dof.hpp"

namespace hddservo::controller {

const EnumNames<LawKind>& law_kind_names() {
  static const EnumNames<LawKind> names{
      {LawKind::pd_lead, "pd_lead"}, {LawKind::ieej_baseline, "ieej_baseline"},
      {LawKind::smc, "smc"},         {LawKind::fssmc, "fssmc"},
      {LawKind::ptos, "ptos"},       {LawKind::cnf, "cnf"},
      {LawKind::two_dof, "two_dof"}, {LawKind::state_space, "state_space"},
      {LawKind::plugin, "plugin"}};
  return names;
}

LawKind law_kind(const Config& c) { return c.enumerated("law", law_kind_names()); }

namespace {
std::unique_ptr<ControlLaw> make_feedback_law(const Config& c, const LawContext& ctx);
}

// A law file with `runout_compensation:` builds the law from the rest of the file and wraps it
// (controller/runout_compensator.hpp); the law's own loader never sees the key.
std::unique_ptr<ControlLaw> make_law(const Config& c, const LawContext& ctx) {
  if (!c.has("runout_compensation")) return make_feedback_law(c, ctx);
  const Config rest(c);  // a deep copy (its lines kept): removing the key leaves `c` as it is
  YAML::Node rest_node = rest.node();
  rest_node.remove("runout_compensation");
  auto inner = make_feedback_law(rest, ctx);
  HarmonicIdentificationParams identification;
  const RunoutCompensationParams p =
      load_runout_compensation(c.at("runout_compensation"), *inner, ctx, nullptr, &identification);
  return std::make_unique<RunoutCompensatedLaw>(std::move(inner), p, identification);
}

namespace {
std::unique_ptr<ControlLaw> make_feedback_law(const Config& c, const LawContext& ctx) {
  switch (law_kind(c)) {
    case LawKind::pd_lead:
      return std::make_unique<PdLeadLaw>(load_pd_lead(c, ctx));
    case LawKind::two_dof:
      return std::make_unique<TwoDofLaw>(load_two_dof(c, ctx));
    case LawKind::ieej_baseline:
      return std::make_unique<IeejBaselineLaw>(load_ieej_baseline(c, ctx.plant),
                                               &ctx.model.discrete);
    case LawKind::smc:
      return make_smc(c, ctx);
    case LawKind::fssmc:
      return make_fssmc(c, ctx);
    case LawKind::ptos:
      return std::make_unique<PtosLaw>(load_ptos(c, ctx));
    case LawKind::cnf:
      return std::make_unique<CnfLaw>(load_cnf(c, ctx));
    case LawKind::state_space:
      return std::make_unique<StateSpaceLaw>(load_state_space(c, ctx));
    case LawKind::plugin:
      return make_plugin_law(c, ctx);
  }
  c.fail("law", "no builder for it");
}
}  // namespace

}  // namespace hddservo::controller
