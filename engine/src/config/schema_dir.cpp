#include "config/schema_dir.hpp"

#include <cstdlib>

namespace arcmas {

std::filesystem::path schema_dir() {
  if (const char* env = std::getenv("ARCMAS_SCHEMA_DIR"); env && *env) return env;
  std::filesystem::path source = ARCMAS_SOURCE_SCHEMA_DIR;
  if (std::filesystem::exists(source / "run.schema.json")) return source;
  return ARCMAS_INSTALL_SCHEMA_DIR;
}

}  // namespace arcmas
