#pragma once
// Disturbances: deterministic signals for a config and seed, one value per call, called once per
// (sub-)sample in order. Each source owns its own Rng seeded from (scenario seed, source name), so
// adding or removing one source never changes the numbers another produces.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/rng.hpp"
#include "plant/model.hpp"

namespace hddservo::plant {

class Disturbance {
 public:
  virtual ~Disturbance() = default;
  virtual std::string name() const = 0;
  // The value for the next (sub-)sample. Real-time safe.
  virtual double next() noexcept = 0;
  // Back to the first sample, same sequence.
  virtual void restart() = 0;
};

// White Gaussian noise, sigma in the unit of where it enters.
class WhiteNoise final : public Disturbance {
 public:
  WhiteNoise(std::string name, double sigma, uint64_t seed);
  std::string name() const override { return name_; }
  double next() noexcept override { return sigma_ * rng_.gaussian(); }
  void restart() override { rng_.reseed(seed_); }

 private:
  std::string name_;
  double sigma_;
  uint64_t seed_;
  Rng rng_;
};

// Seed for one source: splitmix-style mix of the scenario seed and a hash of the source name.
uint64_t source_seed(uint64_t scenario_seed, const std::string& source_name);

struct DisturbanceSet {
  std::vector<std::unique_ptr<Disturbance>> sensor;  // added to the measurement, once per sample [output unit]
  std::vector<std::unique_ptr<Disturbance>> output;  // added to the head position seen by the sensor, once per sample [output unit]
  std::vector<std::unique_ptr<Disturbance>> input;   // added to the plant input, once per sub-sample [input unit]
  void restart();
};

// Builds the set that a scenario's `disturbances:` mapping describes; an absent mapping gives none.
// Keys: sensor_noise_sigma, force_noise_sigma (white), and further sources (see README).
DisturbanceSet make_disturbances(const std::optional<Config>& disturbances, const PlantInfo& plant, uint64_t seed);

}  // namespace hddservo::plant
