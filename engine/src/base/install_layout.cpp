#include "base/install_layout.hpp"

#include <system_error>

#include "base/build_info.hpp"

namespace arcmas {

std::optional<std::filesystem::path> executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return std::nullopt;
  return exe.parent_path();
}

bool running_installed() {
  static const bool installed = [] {
    const auto dir = executable_dir();
    if (!dir) return false;
    std::error_code ec;
    return std::filesystem::is_regular_file(*dir / build_info::data_dir_from_bin() / "arcmas" / "installed", ec);
  }();
  return installed;
}

}  // namespace arcmas
