// Where the JSON Schemas are: $ARCMAS_SCHEMA_DIR, the folder a hosting
// process names (base/install_layout.hpp), the copy installed beside
// the executable (share/arcmas/schemas), the source tree's
// schemas/, or the install prefix's copy.
#pragma once

#include <filesystem>

namespace arcmas {

std::filesystem::path schema_dir();

}  // namespace arcmas
