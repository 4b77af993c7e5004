#include "controller/law_plugin.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <vector>

#include "common/rt_loop.hpp"

namespace hddservo::controller {

PluginLaw::PluginLaw(std::shared_ptr<void> library, const HddservoLawPluginEntry* entry,
                     std::string path)
    : library_(std::move(library)),
      entry_(entry),
      path_(std::move(path)),
      plugin_name_(entry->name ? entry->name : "?") {
  plugin_ = entry_->create();
}

PluginLaw::~PluginLaw() {
  if (plugin_ != nullptr) entry_->destroy(plugin_);
}

void PluginLaw::reset(double position) { plugin_->reset(position); }

UpdateStatus PluginLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  law_plugin::Input p;
  p.seq = in.seq;
  p.measured = in.measured;
  p.reference = in.reference;
  p.reference_missing = in.reference_missing;
  p.ahead = in.ahead;
  p.ahead_count = in.ahead_count;
  p.skipped = in.skipped;
  p.predictions_wanted = in.predictions_wanted;
  out.n_ahead = 0;
  // Count what the plugin allocates: on a thread the loop has armed, the count's growth over the
  // call; otherwise (servo sim, tests) armed for the call alone.
  const bool armed = alloc_counter::armed_this_thread();
  const int64_t before = armed ? alloc_counter::this_thread_count() : 0;
  if (!armed) alloc_counter::arm_this_thread();
  const law_plugin::Status status = plugin_->update(p, out);
  const int64_t made = alloc_counter::this_thread_count() - before;
  if (!armed) alloc_counter::disarm_this_thread();
  if (made > 0) {
    allocations_ += made;
    ++allocating_updates_;
  }
  switch (status) {
    case law_plugin::Status::ok:
      return UpdateStatus::ok;
    case law_plugin::Status::bad_input:
      return UpdateStatus::bad_input;
    case law_plugin::Status::diverged:
      return UpdateStatus::diverged;
  }
  return UpdateStatus::diverged;
}

std::string plugin_library_path(const Config& c) {
  std::filesystem::path path(c.string("library"));
  if (path.is_relative()) path = std::filesystem::path(c.directory()) / path;
  return std::filesystem::absolute(path).lexically_normal().string();
}

namespace {

// The library a `law: plugin` file names, loaded and checked (configure time; each refusal a
// ConfigError at the `library` key): its handle, its entry and its path.
struct LoadedPlugin {
  std::shared_ptr<void> library;
  const HddservoLawPluginEntry* entry = nullptr;
  std::string file;
};

LoadedPlugin load_plugin_library(const Config& c) {
  const std::string file = plugin_library_path(c);
  if (!std::filesystem::exists(file))
    c.fail("library", "no such file " + file + " (build the plugin first)");
  // RTLD_NOW: an unresolved symbol is refused here, not in the loop.
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) c.fail("library", std::string("cannot load ") + file + ": " + dlerror());
  std::shared_ptr<void> library(handle, [](void* h) { dlclose(h); });
  auto entry_fn =
      reinterpret_cast<HddservoLawPluginEntryFn>(dlsym(handle, HDDSERVO_LAW_PLUGIN_ENTRY_SYMBOL));
  if (entry_fn == nullptr)
    c.fail("library", file + " has no symbol " HDDSERVO_LAW_PLUGIN_ENTRY_SYMBOL
                             " (expected a law plugin: HDDSERVO_LAW_PLUGIN(Class, \"name\") of "
                             "controller/law_plugin_api.hpp)");
  const HddservoLawPluginEntry* entry = entry_fn();
  if (entry == nullptr || entry->api_version != HDDSERVO_LAW_PLUGIN_API_VERSION)
    c.fail("library", file + " is built against law plugin interface version " +
                          (entry ? std::to_string(entry->api_version) : std::string("?")) +
                          ", expected version " + std::to_string(HDDSERVO_LAW_PLUGIN_API_VERSION) +
                          " (rebuild it against this tree's controller/law_plugin_api.hpp)");
  if (entry->create == nullptr || entry->destroy == nullptr || entry->name == nullptr)
    c.fail("library", file + ": its entry has no name, create or destroy");
  return {std::move(library), entry, file};
}

}  // namespace

std::string plugin_law_name(const std::string& plugin_name) { return "plugin:" + plugin_name; }

PluginLawIdentity plugin_law_identity(const Config& c) {
  const LoadedPlugin loaded = load_plugin_library(c);
  return {plugin_law_name(loaded.entry->name), loaded.file};
}

std::unique_ptr<ControlLaw> make_plugin_law(const Config& c, const LawContext& ctx) {
  c.expect_only({"law", "source", "library", "params"});
  const LoadedPlugin loaded = load_plugin_library(c);
  const std::shared_ptr<void>& library = loaded.library;
  const HddservoLawPluginEntry* entry = loaded.entry;
  const std::string& file = loaded.file;

  // The params block: a flat mapping of numbers (or booleans).
  std::vector<std::string> names;
  std::vector<double> values;
  if (auto params = c.find("params")) {
    if (!params->is_map()) params->fail("expected a mapping of parameter names to numbers");
    for (const std::string& key : params->keys()) {
      const Config v = params->at(key);
      if (v.node().IsScalar() && (v.node().Scalar() == "true" || v.node().Scalar() == "false")) {
        names.push_back(key);
        values.push_back(params->boolean(key, false) ? 1.0 : 0.0);
      } else {
        names.push_back(key);
        values.push_back(params->number(key));
      }
    }
  }
  std::vector<const char*> name_ptrs;
  for (const std::string& n : names) name_ptrs.push_back(n.c_str());
  law_plugin::Params params;
  params.count = static_cast<int>(names.size());
  params.names = name_ptrs.data();
  params.values = values.data();
  law_plugin::Context context;
  context.sample_time_s = ctx.plant.sample_time_s;
  context.substeps = ctx.plant.control_substeps;
  context.input_limit = ctx.plant.input_limit;
  try {
    context.acceleration_constant = measured_acceleration_constant(ctx.model);
  } catch (const std::invalid_argument&) {
    context.acceleration_constant = 0.0;  // not a rigid body at low frequency
  }
  context.input_unit = ctx.plant.input_unit.c_str();
  context.output_unit = ctx.plant.output_unit.c_str();

  auto law = std::make_unique<PluginLaw>(library, entry, file);
  std::string error;
  try {
    error = law->plugin().configure(params, context);
  } catch (const std::exception& e) {
    error = std::string("configure threw: ") + e.what();
  }
  if (!error.empty())
    c.fail(c.has("params") ? "params" : "library",
           "plugin " + std::string(entry->name) + " (" + file + "): " + error);
  law->reset(0.0);
  return law;
}

std::string plugin_allocation_failure(const ControlLaw& law) {
  const auto* p = dynamic_cast<const PluginLaw*>(&law);
  if (p == nullptr || p->allocations() == 0) return "";
  return "law " + p->name() + " (" + p->library_path() + "): " + std::to_string(p->allocations()) +
         " heap allocations in update() (in " + std::to_string(p->allocating_updates()) +
         " updates): a law must not allocate after configure";
}

}  // namespace hddservo::controller
