#pragma once
// The run's record of controller misses (scenario/controller_misses.hpp) in the loop processes: the
// loop appends to a recorder (real-time safe), write() files the process's half in the run's folder
// after the loop, where `servo sim --controller-misses-from DIR/summary.json` finds it.
#include <spdlog/spdlog.h>

#include <exception>
#include <filesystem>
#include <string>

#include "plant/plant_node.hpp"
#include "scenario/controller_misses.hpp"
#include "scenario/scenario.hpp"
#include "transport/shm_transport.hpp"

namespace hddservo {

// The folder of the launch's resolved scenario (DIR/scenario.yaml), pinned before the process joins
// the shm transport's mount namespace (its own /tmp): the run's records are written there after
// the loop.
inline std::string pinned_run_dir(const std::string& scenario_path) {
  std::string dir = std::filesystem::path(scenario_path).parent_path().string();
  return transport::pin_directory(dir.empty() ? "." : dir);
}

// Runs `write`; an error (the path and why: a full disk, a folder gone) is logged, not thrown, so
// that the process still stops cleanly and reports; `servo sim --controller-misses-from` then
// refuses the run for its missing or incomplete record.
template <typename Write>
void write_or_log(Write&& write) noexcept {
  try {
    write();
  } catch (const std::exception& e) {
    spdlog::error("the record of controller misses: {}", e.what());
  } catch (...) {
    spdlog::error("the record of controller misses: cannot write it");
  }
}

// The plant's half: the controls as the node judged them, the ticks' controls in force, the ticks
// whose position went only into the truth.
struct PlantMissLog {
  explicit PlantMissLog(const std::string& scenario_path) : dir(pinned_run_dir(scenario_path)) {}
  std::string dir;
  scenario::PlantMissRecorder record;
  // After the end-of-run report: a record that cannot be written (a full disk) is logged and
  // costs the run only its replay, never the plant's report of the run.
  void write(const scenario::ScenarioSpec& spec, const plant::PlantNode& node) noexcept {
    write_or_log([&] {
      const int64_t lost = record.lost();
      scenario::write_plant_misses(dir + "/" + scenario::kPlantMissesFile, record.finish(spec),
                                   lost, node.finished());
    });
  }
};

// The controller's half: the answers that superseded received positions.
struct ControllerMissLog {
  explicit ControllerMissLog(const std::string& scenario_path)
      : dir(pinned_run_dir(scenario_path)) {}
  std::string dir;
  scenario::ControllerMissRecorder record;
  void write(const scenario::ScenarioSpec& spec) noexcept {
    write_or_log([&] {
      scenario::write_controller_misses(dir + "/" + scenario::kControllerMissesFile, spec,
                                        record.answers(), record.lost());
    });
  }
};

}  // namespace hddservo
