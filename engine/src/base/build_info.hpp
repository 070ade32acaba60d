// Where this build of arcmas looks for its plugins, schemas and data, and
// its version: fixed when the engine is configured. They live in one
// translation unit, so that a build in another folder recompiles that one
// file and no other.
#pragma once

namespace arcmas::build_info {

const char* version();
/** The build tree's plugin folder (searched by a build-tree binary). */
const char* build_plugin_dir();
/** The install prefix's plugin folder, as configured. */
const char* install_plugin_dir();
/** The plugin folder relative to the installed executable's folder. */
const char* plugin_dir_from_bin();
const char* source_schema_dir();
const char* install_schema_dir();
/** The source tree's tools/ folder (the plot script lives there). */
const char* source_data_dir();
const char* install_data_dir();
/** The data folder (share/) relative to the installed executable's folder. */
const char* data_dir_from_bin();

}  // namespace arcmas::build_info
