#pragma once
// `law: plugin`: a control law from a shared library built against controller/law_plugin_api.hpp.
//
//   law: plugin
//   library: build/examples/pd_lead_plugin/libpd_lead_plugin.so   # relative to this file's folder,
//   or absolute params: { kp: 0.1, kd: 2e-5 }                                 # numbers (or
//   true/false), checked by the plugin
//
// Configure time (the controller process and `servo sim`, before any loop starts): dlopen the
// library once (RTLD_NOW: every symbol resolved now), look up HDDSERVO_LAW_PLUGIN_ENTRY_SYMBOL,
// refuse a missing symbol or an interface version other than HDDSERVO_LAW_PLUGIN_API_VERSION,
// create the law and hand it its params (its error refused at the `params` key). Each is a
// ConfigError naming the law file, the line, the library and what was expected, so the run never
// starts (exit 2). update() converts the input (plain fields, no allocation) and counts the heap
// allocations the plugin makes in it (common/rt_loop.hpp's alloc_counter, armed around the call
// when the calling thread is not armed already): allocations() for the host, which fails the run
// naming the plugin.
#include <memory>
#include <string>

#include "controller/law.hpp"
#include "controller/law_plugin_api.hpp"

namespace hddservo::controller {

// A plugin law's name everywhere (ControlLaw::name(), summary.json's `law`, the controller's log):
// "plugin:" and the name its entry gives (HDDSERVO_LAW_PLUGIN(Class, "name")), never its library's
// file name.
std::string plugin_law_name(const std::string& plugin_name);

// What a `law: plugin` file names, for a process that does not build the law (the monitor, `servo
// sim`'s plots): its library loaded and checked as make_plugin_law does (the same ConfigErrors),
// its entry's name read, the library closed again. `law` as plugin_law_name gives it; `library` the
// resolved path.
struct PluginLawIdentity {
  std::string law, library;
};
PluginLawIdentity plugin_law_identity(const Config& law_config);
// The library a `law: plugin` file names, as an absolute path (a relative one is relative to the
// file's folder), without loading it.
std::string plugin_library_path(const Config& law_config);

class PluginLaw final : public ControlLaw {
 public:
  PluginLaw(std::shared_ptr<void> library, const HddservoLawPluginEntry* entry, std::string path);
  ~PluginLaw() override;
  PluginLaw(const PluginLaw&) = delete;
  PluginLaw& operator=(const PluginLaw&) = delete;

  std::string name() const override { return plugin_law_name(plugin_name_); }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;

  law_plugin::LawPlugin& plugin() { return *plugin_; }
  const std::string& library_path() const { return path_; }
  // Heap allocations the plugin made inside update() so far, and in how many updates.
  int64_t allocations() const { return allocations_; }
  int64_t allocating_updates() const { return allocating_updates_; }

 private:
  std::shared_ptr<void> library_;  // dlclose when the last law from it is gone
  const HddservoLawPluginEntry* entry_;
  law_plugin::LawPlugin* plugin_ = nullptr;
  std::string path_, plugin_name_;
  int64_t allocations_ = 0, allocating_updates_ = 0;
};

// Keys: law, source, library, params.
std::unique_ptr<ControlLaw> make_plugin_law(const Config& c, const LawContext& ctx);

// The failure text of a law whose plugin allocated in update(), or "" (any other law, or none
// allocated).
std::string plugin_allocation_failure(const ControlLaw& law);

}  // namespace hddservo::controller
