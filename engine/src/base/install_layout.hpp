// Where the running executable sits, and whether it is an installed one.
// `cmake --install` writes the marker share/arcmas/installed beside bin/;
// an installed arcmas then reads only its own prefix (its plugins, schemas
// and data, found relative to the executable, so a moved prefix still
// works) and the folders the user names, never the build or source tree it
// was made from. A binary in the build tree has no marker and keeps
// finding the build tree's plugins and the source tree's schemas.
#pragma once

#include <filesystem>
#include <optional>

namespace arcmas {

/** The folder of the running executable (from /proc/self/exe), if known. */
std::optional<std::filesystem::path> executable_dir();

/** Whether the running executable was installed (the marker is beside it). */
bool running_installed();

}  // namespace arcmas
