// A law plugin compiled against another interface version (as if built from an older or newer
// tree).
#include "controller/law_plugin_api.hpp"

#undef HDDSERVO_LAW_PLUGIN_API_VERSION
#define HDDSERVO_LAW_PLUGIN_API_VERSION 99u

namespace {
using namespace hddservo::law_plugin;
class OtherVersionPlugin final : public LawPlugin {
 public:
  std::string configure(const Params&, const Context&) override { return ""; }
  void reset(double) override {}
  Status update(const Input&, ControlOutput& out) noexcept override {
    out.u[0] = 0.0;
    return Status::ok;
  }
};
}  // namespace

HDDSERVO_LAW_PLUGIN(OtherVersionPlugin, "other_version_plugin")
