// Finds plugin shared objects by name, loads them with RTLD_NOW|RTLD_LOCAL,
// and checks the handshake (ABI version, struct size, kind, vtable size)
// before anything else of the plugin is touched. Sizes larger than the
// host's own layouts are accepted (see the growth rule in abi.h). Libraries
// stay loaded for the life of the loader: nothing is unloaded mid-run.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/abi.h"

namespace arcmas {

struct LoadedPlugin {
  std::filesystem::path path;
  const arcmas_plugin_descriptor* descriptor{nullptr};
};

/** A plugin file found on the search path, before anything of it is loaded. */
struct PluginFile {
  std::string name;              ///< the file name without ".so": the name YAML uses
  std::filesystem::path path;    ///< the file
  std::filesystem::path folder;  ///< the search folder it was found in
  /** The file of the same name in an earlier folder, which `load` picks
   *  instead of this one; empty when this one is the first. */
  std::filesystem::path shadowed_by;
};

class PluginLoader {
 public:
  /** The default search path: lib/arcmas/plugins beside the executable's
   *  folder (an installed prefix, wherever it was moved), the build tree's
   *  plugin folder, the configured install prefix's, then every folder of
   *  ARCMAS_PLUGIN_PATH (colon-separated). */
  PluginLoader();
  ~PluginLoader();
  PluginLoader(const PluginLoader&) = delete;
  PluginLoader& operator=(const PluginLoader&) = delete;

  /** Folders given in YAML (`plugin_path`) are searched after the others. */
  void add_search_dir(const std::filesystem::path& dir);
  const std::vector<std::filesystem::path>& search_dirs() const { return dirs_; }

  /** Load "<name>.so" from the first folder that has it (or the path itself
   *  if @p name contains a '/') and check that it is of @p kind. Throws
   *  std::runtime_error with one line naming the file, what was expected
   *  and what was found. Loading the same name twice returns the same
   *  (asking for it again as another kind is still an error). The checks, in
   *  order: entry symbol, non-null descriptor, ABI version, descriptor size
   *  (at least the oldest layout), kind, vtable and its size (likewise),
   *  create/destroy/last_error, and, when loaded by name, that the
   *  descriptor's name is that name. */
  const LoadedPlugin& load(const std::string& name, arcmas_kind kind);

  /** As load(), but any kind the host knows is accepted: for commands that
   *  inspect plugins rather than run them. */
  const LoadedPlugin& load_any(const std::string& name);

  /** Names of the plugins found on the search path (for error messages). */
  std::vector<std::string> available() const;

  /** Every plugin file on the search path, folder by folder in search order
   *  and by file name within a folder; a name found again in a later folder
   *  is listed too, with the file that wins over it. */
  std::vector<PluginFile> files() const;

 private:
  const LoadedPlugin& load_checked(const std::string& name, std::optional<arcmas_kind> kind);

  std::vector<std::filesystem::path> dirs_;
  std::map<std::string, LoadedPlugin> loaded_;
  std::vector<void*> handles_;
};

/** "plant", "operator", ...; "unknown" for a number outside arcmas_kind. */
const char* kind_name(uint32_t kind);

}  // namespace arcmas
