#include "config/schema_dir.hpp"

#include <cstdlib>
#include <string>
#include <system_error>

#include "config/config_error.hpp"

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
  // An installed arcmas reads the schemas installed with it (share/arcmas/
  // schemas beside bin/), wherever its prefix was moved; the build tree has
  // none there and reads the source tree's.
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = (exe.parent_path() / ARCMAS_DATA_DIR_FROM_BIN / "arcmas" / "schemas").lexically_normal();
    if (fs::exists(beside / "run.schema.json", ec)) return beside;
  }
  fs::path source = ARCMAS_SOURCE_SCHEMA_DIR;
  if (fs::exists(source / "run.schema.json", ec)) return source;
  return ARCMAS_INSTALL_SCHEMA_DIR;
}

}  // namespace arcmas
