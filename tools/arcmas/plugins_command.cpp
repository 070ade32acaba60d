// arcmas plugins: every plugin file on the search path, with the kind, name
// and version its descriptor declares, the file, and the search folder it was
// found in. When a name is found in more than one folder, the first folder in
// search order wins; the others are listed and marked as not used.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "plugin/plugin_loader.hpp"

namespace arcmas::cli {

namespace {

struct PluginsOptions {
  std::vector<std::string> plugin_path;
};

ExitCode list_plugins(const PluginsOptions& o) {
  PluginLoader loader;
  for (const auto& dir : o.plugin_path) loader.add_search_dir(dir);

  fmt::print("search folders, in order (a name found in two folders is taken from the first):\n");
  const auto& dirs = loader.search_dirs();
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    std::error_code ec;
    fmt::print("  {}  {}{}\n", i + 1, dirs[i].string(),
               std::filesystem::is_directory(dirs[i], ec) ? "" : "  (absent)");
  }

  std::vector<std::vector<std::string>> rows;
  rows.push_back({"kind", "name", "version", "folder", "path", "note"});
  for (const auto& f : loader.files()) {
    const auto folder = std::find(dirs.begin(), dirs.end(), f.folder) - dirs.begin() + 1;
    std::string kind, version, note;
    try {
      const LoadedPlugin& p = loader.load_any(f.path.string());
      kind = kind_name(p.descriptor->kind);
      version = p.descriptor->version ? p.descriptor->version : "";
      if (f.name != p.descriptor->name)
        note = fmt::format("not loadable by name: it calls itself '{}'", p.descriptor->name);
    } catch (const std::exception& e) {
      kind = "?";
      note = fmt::format("not a usable plugin: {}", e.what());
    }
    if (!f.shadowed_by.empty()) note = fmt::format("not used: {} comes first", f.shadowed_by.string());
    rows.push_back({kind, f.name, version, std::to_string(folder), f.path.string(), note});
  }
  if (rows.size() == 1) {
    fmt::print("\nno plugins found\n");
    return kComplete;
  }
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], r[c].size());
  fmt::print("\n");
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t c = 0; c < r.size(); ++c)
      line += c + 1 < r.size() ? fmt::format("{:<{}}  ", r[c], width[c]) : r[c];
    while (!line.empty() && line.back() == ' ') line.pop_back();
    fmt::print("{}\n", line);
  }
  return kComplete;
}

}  // namespace

Command add_plugins_command(CLI::App& app) {
  auto o = std::make_shared<PluginsOptions>();
  auto* cmd = app.add_subcommand(
      "plugins",
      "List the plugins found on the search path: kind, name, version, file and search folder. "
      "The path is lib/arcmas/plugins beside the executable's folder (an installed prefix), the build "
      "tree's plugin folder, the install prefix's, then ARCMAS_PLUGIN_PATH (colon-separated) and "
      "--plugin-path; a name found twice is taken from the first folder that has it.");
  cmd->add_option("--plugin-path", o->plugin_path,
                  "Search this folder too, after the others (as a scenario's plugin_path does); repeatable")
      ->check(CLI::ExistingDirectory);  // a mistyped folder is not searched in silence
  return Command{cmd, [o] { return list_plugins(*o); }};
}

const CommandRegistration kPluginsCommand{110, add_plugins_command};

}  // namespace arcmas::cli
