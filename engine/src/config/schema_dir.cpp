#include "config/schema_dir.hpp"

#include <cstdlib>
#include <string>
#include <system_error>

#include "base/build_info.hpp"
#include "base/install_layout.hpp"
#include "base/errors.hpp"

namespace arcmas {

std::filesystem::path schema_dir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const char* env = std::getenv("ARCMAS_SCHEMA_DIR"); env && *env) {
    // Checked here, so that a wrong setting is named as such and not taken
    // for a missing schema file of the run.
    if (!fs::is_regular_file(fs::path(env) / "run.schema.json", ec))
      throw ConfigError(std::string("ARCMAS_SCHEMA_DIR=") + env +
                        ": no run.schema.json there; point it at a schemas/ folder of arcmas, or unset it");
    return env;
  }
  // A hosting process (the Python module) names its arcmas's schemas.
  if (const auto* home = engine_home(); home && !home->schema_dir.empty()) return home->schema_dir;
  // An installed arcmas reads the schemas installed with it (share/arcmas/
  // schemas beside bin/), wherever its prefix was moved, and no others; the
  // build tree has none there and reads the source tree's.
  if (const auto exe = executable_dir()) {
    const fs::path beside = (*exe / build_info::data_dir_from_bin() / "arcmas" / "schemas").lexically_normal();
    if (running_installed() || fs::exists(beside / "run.schema.json", ec)) return beside;
  }
  fs::path source = build_info::source_schema_dir();
  if (fs::exists(source / "run.schema.json", ec)) return source;
  return build_info::install_schema_dir();
}

}  // namespace arcmas
