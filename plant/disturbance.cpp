#include "plant/disturbance.hpp"

namespace hddservo::plant {

WhiteNoise::WhiteNoise(std::string name, double sigma, uint64_t seed)
    : name_(std::move(name)), sigma_(sigma), seed_(seed), rng_(seed) {}

uint64_t source_seed(uint64_t scenario_seed, const std::string& source_name) {
  // FNV-1a over the name, then one splitmix64 round with the scenario seed.
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : source_name) h = (h ^ c) * 1099511628211ULL;
  uint64_t z = scenario_seed ^ h;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void DisturbanceSet::restart() {
  for (auto* group : {&sensor, &output, &input})
    for (auto& d : *group) d->restart();
}

DisturbanceSet make_disturbances(const std::optional<Config>& cfg, const PlantInfo& plant, uint64_t seed) {
  DisturbanceSet set;
  if (!cfg) return set;
  cfg->expect_only({"sensor_noise_sigma", "force_noise_sigma"});
  (void)plant;
  if (const double s = cfg->number("sensor_noise_sigma", 0.0, Range::non_negative()); s > 0.0)
    set.sensor.push_back(std::make_unique<WhiteNoise>("sensor_noise", s, source_seed(seed, "sensor_noise")));
  if (const double s = cfg->number("force_noise_sigma", 0.0, Range::non_negative()); s > 0.0)
    set.input.push_back(std::make_unique<WhiteNoise>("force_noise", s, source_seed(seed, "force_noise")));
  return set;
}

}  // namespace hddservo::plant
