// arcmas describe PLUGIN...: a plugin's parameters as a Markdown table read
// from the JSON Schema the plugin embeds: name (nested keys flattened as
// a.b, a[] and a.<key>), type, unit ("x-unit"), default, bounds and
// description; for a plant, also its signals (category, unit, range,
// nominal) from its describe() with its default parameters, and for a
// plant that describes a model file's variables (the fmu plant's "fmu"),
// every one of them with causality, variability, type, unit and range.
// arcmas describe SCENARIO.yaml: the signals of the scenario's plant, built
// as a run builds it (for a plant that needs its params or files), with the
// scenario's schedules. docs/reference/plugins.md is this command's output for every
// shipped plugin (tools/docs/gen_reference.py writes it, and the test
// "docs: generated reference is up to date" keeps it so).
// arcmas describe --metric-kinds: the registry of metric kinds as the
// Markdown page docs/reference/metric-kinds.md (tests/test_metric_registry.cpp
// keeps that page equal to this output); with --json, as a JSON list, from
// which tools/docs/gen_reference.py writes the schemas' enum of kinds.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "base/errors.hpp"
#include "plugin/param_rows.hpp"
#include "plugin/plugin_loader.hpp"
#include "run/plant_signals.hpp"
#include "sim/signal_table.hpp"
#include "sim/metrics.hpp"

namespace arcmas::cli {

namespace {

struct DescribeOptions {
  std::vector<std::string> plugins;
  std::vector<std::string> plugin_path;
  bool metric_kinds{false};
  bool json{false};
};

/** A table cell: one line, with the column separator escaped. */
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string code(const std::string& text) { return text.empty() ? "" : "`" + cell(text) + "`"; }

std::string section(const arcmas_plugin_descriptor& d) {
  std::string out = fmt::format("## {}\n\n{} plugin, version {}.\n", d.name, kind_name(d.kind),
                                d.version ? d.version : "unstated");
  if (d.param_schema == nullptr) return out + "\nIt takes no parameters.\n";
  const auto schema = nlohmann::ordered_json::parse(d.param_schema);
  if (const auto text = schema.value("description", ""); !text.empty()) out += "\n" + text + "\n";
  const auto rows = param_rows(schema);
  if (rows.empty()) return out + "\nIt takes no parameters.\n";
  out += "\n| parameter | type | unit | default | bounds | description |\n|---|---|---|---|---|---|\n";
  for (const auto& r : rows)
    out += fmt::format("| {}{} | {} | {} | {} | {} | {} |\n", code(r.path), r.required ? " (required)" : "",
                       cell(r.type), cell(r.unit), code(r.default_value), cell(r.bounds), cell(r.description));
  return out;
}

/** A number as a table shows it: shortest round trip, "" when absent. */
std::string number_cell(const nlohmann::json& entry, const char* key) {
  const auto it = entry.find(key);
  return it == entry.end() || !it->is_number() ? std::string() : fmt::format("{}", it->get<double>());
}

/** The variables a plant built from a model file lists under
 *  describe()'s "fmu" (the fmu plant): every one, mapped or not. */
std::string fmu_variable_section(const nlohmann::json& description) {
  const auto fmu = description.find("fmu");
  if (fmu == description.end() || !fmu->is_object() || !fmu->contains("variables")) return "";
  std::string out = fmt::format("\n### FMU variables\n\n{} (FMI {}, {}, from {}).\n\n",
                                code(fmu->value("model_name", "")), cell(fmu->value("fmi_version", "")),
                                cell(fmu->value("interface", "")), cell(fmu->value("generation_tool", "")));
  out += "| variable | causality | variability | type | unit | range | start |\n|---|---|---|---|---|---|---|\n";
  for (const auto& v : fmu->at("variables")) {
    const std::string lo = number_cell(v, "min"), hi = number_cell(v, "max");
    const std::string range = lo.empty() && hi.empty() ? "" : (lo.empty() ? "-inf" : lo) + " .. " + (hi.empty() ? "inf" : hi);
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", code(v.value("name", "")), cell(v.value("causality", "")),
                       cell(v.value("variability", "")), cell(v.value("type", "")), cell(v.value("unit", "")),
                       cell(range), cell(number_cell(v, "start")));
  }
  return out;
}

std::string signal_section(const DescribedPlant& plant) {
  std::string out = "\n### Signals\n\n| signal | category | unit | range | nominal |\n|---|---|---|---|---|\n";
  for (const auto& r : signal_rows(plant.description, plant.plugin, plant.schedules))
    out += fmt::format("| {} | {} | {} | {} | {} |\n", code(r.name), r.category, cell(r.unit), cell(r.range),
                       cell(r.nominal));
  return out + fmu_variable_section(plant.description);
}

/** A plant's signals with its default params, or why they cannot be shown. */
std::string plant_signals(const LoadedPlugin& plugin) {
  try {
    return signal_section(describe_plant_plugin(plugin));
  } catch (const std::exception& e) {
    return fmt::format(
        "\n### Signals\n\nIts signals depend on its parameters, which have no defaults here ({}); "
        "`arcmas describe SCENARIO.yaml` shows them for a scenario's plant.\n",
        cell(e.what()));
  }
}

bool is_yaml_file(const std::string& arg) {
  const std::filesystem::path p(arg);
  return (p.extension() == ".yaml" || p.extension() == ".yml") && std::filesystem::is_regular_file(p);
}

ExitCode describe(const DescribeOptions& o) {
  if (o.metric_kinds) {
    if (!o.plugins.empty()) {
      fmt::print(stderr, "error: describe: --metric-kinds takes no plugin names\n");
      return kBadInput;
    }
    if (!o.json) {
      fmt::print("{}", metric_kinds_markdown());
      return kComplete;
    }
    nlohmann::json kinds = nlohmann::json::array();
    for (const auto& k : metric_kinds())
      kinds.push_back({{"name", k.name}, {"keys", k.keys}, {"required", k.required}, {"description", k.description}});
    fmt::print("{}\n", kinds.dump(2));
    return kComplete;
  }
  if (o.json) {
    fmt::print(stderr, "error: describe: --json goes with --metric-kinds\n");
    return kBadInput;
  }
  if (o.plugins.empty()) {
    fmt::print(stderr, "error: describe: name a plugin, or give --metric-kinds\n");
    return kBadInput;
  }
  PluginLoader loader;
  for (const auto& dir : o.plugin_path) loader.add_search_dir(dir);
  std::string out;
  for (const auto& name : o.plugins) {
    if (is_yaml_file(name)) {
      try {
        const DescribedPlant plant = describe_scenario_plant(name);
        out += (out.empty() ? "" : "\n") + fmt::format("## {}: plant {}\n", name, plant.plugin) + signal_section(plant);
      } catch (const ConfigError& e) {
        fmt::print(stderr, "error: {}\n", e.what());
        return kBadInput;
      } catch (const std::exception& e) {
        fmt::print(stderr, "error: describe: {}: {}\n", name, e.what());
        return kBadInput;
      }
      continue;
    }
    try {
      const LoadedPlugin& p = loader.load_any(name);
      out += (out.empty() ? "" : "\n") + section(*p.descriptor);
      if (p.descriptor->kind == ARCMAS_KIND_PLANT) out += plant_signals(p);
    } catch (const nlohmann::json::exception& e) {
      fmt::print(stderr, "error: describe: {}: its parameter schema is not JSON: {}\n", name, e.what());
      return kBadInput;
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: describe: {}: {}\n", name, e.what());
      return kBadInput;
    }
  }
  fmt::print("{}", out);
  return kComplete;
}

}  // namespace

Command add_describe_command(CLI::App& app) {
  auto o = std::make_shared<DescribeOptions>();
  auto* cmd = app.add_subcommand(
      "describe",
      "Print a plugin's parameters as a Markdown table (name, type, unit, default, bounds, "
      "description) from the JSON Schema it embeds; nested keys are written a.b, a[] (list "
      "elements) and a.<key> (a map's values), and for a plant its signals (category, unit, range, nominal); "
      "for a SCENARIO.yaml, the signals of its plant as a run builds it; or, with --metric-kinds, the metric "
      "kinds a scenario may declare.");
  cmd->add_option("plugins", o->plugins,
                  "Plugin names (searched as `arcmas plugins` lists), paths to .so files, or scenario files (.yaml)");
  cmd->add_flag("--metric-kinds", o->metric_kinds,
                "Print the metric kinds (their keys and values) as a Markdown page instead");
  cmd->add_flag("--json", o->json,
                "With --metric-kinds: print them as a JSON list of {name, keys, required, description}");
  cmd->add_option("--plugin-path", o->plugin_path, "Search this folder too, after the others; repeatable")
      ->check(CLI::ExistingDirectory);  // a mistyped folder is not searched in silence
  return Command{cmd, [o] { return describe(*o); }};
}

const CommandRegistration kDescribeCommand{120, add_describe_command};

}  // namespace arcmas::cli
