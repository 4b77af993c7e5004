#pragma once
// The interface of a control law built as a shared library (`law: plugin`,
// controller/law_plugin.hpp), version HDDSERVO_LAW_PLUGIN_API_VERSION. A plugin includes this
// header only (and, through it, common/loop_signals.hpp and common/reference.hpp: plain structs);
// it needs neither yaml-cpp nor Eigen.
//
// A plugin is a class derived from LawPlugin, exported once with
//   HDDSERVO_LAW_PLUGIN(MyLaw, "my_law")
// which defines the C entry point `hddservo_law_plugin_entry`: it returns a LawPluginEntry holding
// the interface version the plugin was compiled against, its name and its factory. The host (the
// controller process and `servo sim`) dlopens the library once at configure time, refuses a missing
// entry point or another version before anything starts (exit 2, naming the file and what it
// expected), then calls:
//   configure(params, context)  once: check the `params:` block, design, size every buffer; return
//   "" or the
//                               error (the host prefixes the law file, line and key);
//   reset(position)             the head at rest at `position` [output unit];
//   update(in, out)             one sample, real time: no allocation, lock, log, I/O or throw. Fill
//   out.u[0..n_u)
//                               [input unit], and, to ride missed deadlines,
//                               out.u_ahead[0..n_ahead) with the answers predicted for the next
//                               samples (law.hpp, ControlOutput).
// The host counts the heap allocations made inside update() (common/rt_loop.hpp's alloc_counter):
// any fails the run, naming the plugin.
//
// The version changes whenever a struct or a virtual function here changes; a plugin built against
// another version must be rebuilt.
#include <cstdint>
#include <string>

#include "common/loop_signals.hpp"
#include "common/reference.hpp"

#define HDDSERVO_LAW_PLUGIN_API_VERSION 2u

namespace hddservo::law_plugin {

using hddservo::ControlOutput;
using hddservo::kMaxAhead;
using hddservo::kMaxSubsteps;
using hddservo::LawMode;
using hddservo::Reference;

// The sample's inputs, as the built-in laws get them (controller/law.hpp, ControlInput).
struct Input {
  int64_t seq = 0;        // sample index k
  double measured = 0.0;  // y_k [output unit]
  Reference reference;    // r_k (the last one held if reference_missing)
  bool reference_missing = false;
  const Reference* ahead = nullptr;  // r_{k+1} .. r_{k+ahead_count}, for predictions
  int ahead_count = 0;
  // Samples skipped since the previous update (a stalled controller): the plant ran every period of
  // them, with the last answer's u_ahead, then its last input held (controller/law.hpp,
  // ControlInput::skipped).
  int64_t skipped = 0;
  bool predictions_wanted = true;
};

enum class Status : int8_t { ok = 0, bad_input = 1, diverged = 2 };

// What the plant tells a law at configure time (common/plant_design.hpp, PlantInfo).
struct Context {
  double sample_time_s = 0.0;  // T [s]: update() runs once per T
  int substeps = 1;            // n_u: out.n_u sub-sample inputs per sample, at T / n_u
  double input_limit = 0.0;    // the amplifier's |u| limit [input unit]; 0: none
  double acceleration_constant =
      0.0;  // the plant's rigid body [output unit / (s^2 input unit)]; 0: not one
  const char* input_unit = "A";
  const char* output_unit = "track";
};

// The law file's `params:` block: a flat mapping of names to numbers (true/false read as 1/0).
struct Params {
  int count = 0;
  const char* const* names = nullptr;
  const double* values = nullptr;
  bool has(const char* name) const {
    for (int i = 0; i < count; ++i)
      if (std::string(names[i]) == name) return true;
    return false;
  }
  double get(const char* name, double fallback) const {
    for (int i = 0; i < count; ++i)
      if (std::string(names[i]) == name) return values[i];
    return fallback;
  }
};

class LawPlugin {
 public:
  virtual ~LawPlugin() = default;
  // "" when the parameters are good and the law is designed; else what is wrong, naming the
  // parameter.
  virtual std::string configure(const Params& params, const Context& context) = 0;
  virtual void reset(double position) = 0;
  virtual Status update(const Input& in, ControlOutput& out) noexcept = 0;
};

}  // namespace hddservo::law_plugin

extern "C" {
struct HddservoLawPluginEntry {
  uint32_t api_version;  // HDDSERVO_LAW_PLUGIN_API_VERSION the plugin was compiled against
  const char* name;      // the law's name (ControlLaw::name() of the host's adapter: "plugin:NAME")
  hddservo::law_plugin::LawPlugin* (*create)();
  void (*destroy)(hddservo::law_plugin::LawPlugin*);
};
// The one symbol the host looks up.
typedef const HddservoLawPluginEntry* (*HddservoLawPluginEntryFn)();
}
#define HDDSERVO_LAW_PLUGIN_ENTRY_SYMBOL "hddservo_law_plugin_entry"

#define HDDSERVO_LAW_PLUGIN(Class, Name)                                          \
  extern "C" __attribute__((visibility("default"))) const HddservoLawPluginEntry* \
  hddservo_law_plugin_entry() {                                                   \
    static const HddservoLawPluginEntry entry{                                    \
        HDDSERVO_LAW_PLUGIN_API_VERSION, Name,                                    \
        []() -> hddservo::law_plugin::LawPlugin* { return new Class(); },         \
        [](hddservo::law_plugin::LawPlugin* p) { delete p; }};                    \
    return &entry;                                                                \
  }
