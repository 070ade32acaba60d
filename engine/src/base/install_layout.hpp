// Where the running arcmas sits, and whether it is an installed one.
// `cmake --install` writes the marker share/arcmas/installed beside bin/;
// an installed arcmas then reads only its own prefix (its plugins, schemas
// and data, found relative to the executable, so a moved prefix still
// works) and the folders the user names, never the build or source tree it
// was made from. A binary in the build tree has no marker and keeps
// finding the build tree's plugins and the source tree's schemas.
//
// A process that is not bin/arcmas but hosts the engine (the Python module,
// inside python3) says where its arcmas is with set_engine_home() before
// its first run: the executable then stands for /proc/self/exe, for the
// worker processes, the plot script and the marker, and its plugin and
// schema folders are searched first.
#pragma once

#include <filesystem>
#include <optional>

namespace arcmas {

/** The arcmas a hosting process acts for; each path absolute. */
struct EngineHome {
  std::filesystem::path executable;  // bin/arcmas: compare's and sweep's workers, `plot`
  std::filesystem::path plugin_dir;  // searched before every other plugin folder
  std::filesystem::path schema_dir;  // the JSON Schemas (ARCMAS_SCHEMA_DIR still wins)
};

/** Set once, before the first run; the executable's folder then replaces
 *  /proc/self/exe's everywhere. */
void set_engine_home(EngineHome home);

/** The home set by set_engine_home(), or nullptr for bin/arcmas itself. */
const EngineHome* engine_home();

/** The arcmas executable of this process: the engine home's, else
 *  /proc/self/exe. */
std::filesystem::path arcmas_executable();

/** The folder of arcmas_executable(), if known. */
std::optional<std::filesystem::path> executable_dir();

/** Whether that executable was installed (the marker is beside it). */
bool running_installed();

}  // namespace arcmas
