#include "base/install_layout.hpp"

#include <memory>
#include <system_error>

#include "base/build_info.hpp"

namespace arcmas {

namespace {

std::unique_ptr<const EngineHome>& home_slot() {
  static std::unique_ptr<const EngineHome> home;
  return home;
}

bool installed_beside(const std::optional<std::filesystem::path>& dir) {
  if (!dir) return false;
  std::error_code ec;
  return std::filesystem::is_regular_file(*dir / build_info::data_dir_from_bin() / "arcmas" / "installed", ec);
}

}  // namespace

void set_engine_home(EngineHome home) { home_slot() = std::make_unique<const EngineHome>(std::move(home)); }

const EngineHome* engine_home() { return home_slot().get(); }

std::filesystem::path arcmas_executable() {
  if (const auto* home = engine_home()) return home->executable;
  std::error_code ec;
  return std::filesystem::read_symlink("/proc/self/exe", ec);
}

std::optional<std::filesystem::path> executable_dir() {
  const auto exe = arcmas_executable();
  if (exe.empty()) return std::nullopt;
  return exe.parent_path();
}

bool running_installed() {
  // bin/arcmas does not move while it runs; a hosting process's home is
  // looked at as it is now.
  if (engine_home()) return installed_beside(executable_dir());
  static const bool installed = installed_beside(executable_dir());
  return installed;
}

}  // namespace arcmas
