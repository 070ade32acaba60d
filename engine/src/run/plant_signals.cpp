#include "run/plant_signals.hpp"

#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/run_config.hpp"
#include "config/schema_dir.hpp"
#include "arcmas/schema_defaults.hpp"
#include "plugin/plugin_instance.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

DescribedPlant describe_plant_plugin(const LoadedPlugin& plugin) {
  const Document doc = load_yaml_text("params: {}\n", "(default params)");
  const PlantInstance plant(plugin, doc, "/params", {{"name", plugin.descriptor->name}, {"seed", 0}, {"sample_period_s", 1.0}});
  return {plugin.descriptor->name, plant.describe(), {}};
}

DescribedPlant describe_scenario_plant(const std::filesystem::path& scenario) {
  Document doc = load_yaml_file(scenario);
  const nlohmann::json schema = load_schema_file(schema_dir() / "scenario.schema.json");
  validate_against(doc, schema);
  if (!doc.json.contains("scenario"))
    throw ConfigError(locate(doc.map, "", "not a scenario: expected a top-level 'scenario' key"));
  sdk::fill_defaults(doc.json, schema);
  PluginLoader loader;
  if (doc.json.contains("plugin_path"))
    for (std::size_t i = 0; i < doc.json.at("plugin_path").size(); ++i)
      loader.add_search_dir(
          resolve_relative(doc, "/plugin_path/" + std::to_string(i), doc.json.at("plugin_path").at(i).get<std::string>()));
  const RunConfig config = read_run_config(doc, ConfigPart::scenario);
  const Assembly parts(doc, config, loader, ConfigPart::scenario);
  return {config.plant_plugin, parts.plant_description, parts.schedule_names};
}

}  // namespace arcmas
