#include "base/build_info.hpp"

namespace arcmas::build_info {

const char* version() { return ARCMAS_VERSION; }
const char* build_plugin_dir() { return ARCMAS_BUILD_PLUGIN_DIR; }
const char* install_plugin_dir() { return ARCMAS_INSTALL_PLUGIN_DIR; }
const char* plugin_dir_from_bin() { return ARCMAS_PLUGIN_DIR_FROM_BIN; }
const char* source_schema_dir() { return ARCMAS_SOURCE_SCHEMA_DIR; }
const char* install_schema_dir() { return ARCMAS_INSTALL_SCHEMA_DIR; }
const char* source_data_dir() { return ARCMAS_SOURCE_DATA_DIR; }
const char* install_data_dir() { return ARCMAS_INSTALL_DATA_DIR; }
const char* data_dir_from_bin() { return ARCMAS_DATA_DIR_FROM_BIN; }

}  // namespace arcmas::build_info
