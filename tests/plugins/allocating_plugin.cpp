// A law plugin that breaks the real-time rule: update() allocates (a std::vector per sample).
#include <vector>

#include "controller/law_plugin_api.hpp"

namespace {
using namespace hddservo::law_plugin;
class AllocatingPlugin final : public LawPlugin {
 public:
  std::string configure(const Params&, const Context& ctx) override {
    n_u_ = ctx.substeps;
    return "";
  }
  void reset(double) override {}
  Status update(const Input& in, ControlOutput& out) noexcept override {
    std::vector<double> history(16, in.measured);  // the allocation the host must catch
    out.n_u = n_u_;
    for (int i = 0; i < n_u_; ++i) out.u[i] = -1e-4 * (history.back() - in.reference.position);
    return Status::ok;
  }

 private:
  int n_u_ = 1;
};
}  // namespace

HDDSERVO_LAW_PLUGIN(AllocatingPlugin, "allocating_plugin")
