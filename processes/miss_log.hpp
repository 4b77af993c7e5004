#pragma once
// The run's record of controller misses (scenario/controller_misses.hpp) in the loop processes: the
// loop appends to a recorder (real-time safe), write() files the process's half in the run's folder
// after the loop, where `servo sim --controller-misses-from DIR/summary.json` finds it.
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

// The plant's half: the controls as the node judged them, the ticks' controls in force, the ticks
// whose position went only into the truth.
struct PlantMissLog {
  explicit PlantMissLog(const std::string& scenario_path) : dir(pinned_run_dir(scenario_path)) {}
  std::string dir;
  scenario::PlantMissRecorder record;
  void write(const scenario::ScenarioSpec& spec, const plant::PlantNode& node) {
    const int64_t lost = record.lost();
    scenario::write_plant_misses(dir + "/" + scenario::kPlantMissesFile, record.finish(spec), lost,
                                 node.finished());
  }
};

// The controller's half: the answers that superseded received positions.
struct ControllerMissLog {
  explicit ControllerMissLog(const std::string& scenario_path)
      : dir(pinned_run_dir(scenario_path)) {}
  std::string dir;
  scenario::ControllerMissRecorder record;
  void write(const scenario::ScenarioSpec& spec) {
    scenario::write_controller_misses(dir + "/" + scenario::kControllerMissesFile, spec,
                                      record.answers(), record.lost());
  }
};

}  // namespace hddservo
