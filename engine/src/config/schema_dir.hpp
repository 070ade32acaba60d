// Where the JSON Schemas are: $ARCMAS_SCHEMA_DIR, the source tree's
// schemas/, or the installed copy.
#pragma once

#include <filesystem>

namespace arcmas {

std::filesystem::path schema_dir();

}  // namespace arcmas
