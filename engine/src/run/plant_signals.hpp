// A plant's description for `arcmas describe`: from a plugin alone, created
// with its default parameters, or from a scenario, whose plant is built as a
// run builds it (its params, files and schedules), for a plant that cannot
// be created without them.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "plugin/plugin_loader.hpp"

namespace arcmas {

struct DescribedPlant {
  std::string plugin;
  nlohmann::json description;          // its describe()
  std::vector<std::string> schedules;  // a scenario's schedule signals (none for a plugin alone)
};

/** @p plugin (a plant) created with no params, so with its schema's
 *  defaults. std::exception with the plugin's reason when it needs some. */
DescribedPlant describe_plant_plugin(const LoadedPlugin& plugin);

/** The plant of @p scenario, as `run` would build it. ConfigError,
 *  located, on a bad scenario. */
DescribedPlant describe_scenario_plant(const std::filesystem::path& scenario);

}  // namespace arcmas
