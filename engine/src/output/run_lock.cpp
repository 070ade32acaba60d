#include "output/run_lock.hpp"

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

namespace {

namespace fs = std::filesystem;

constexpr std::string_view kInUse = ": run directory in use by ";

FileLock take(const fs::path& dir) {
  const fs::path file = RunLock::file_of(dir);
  std::string holder;
  if (auto lock = FileLock::try_take(file, &holder)) return std::move(*lock);
  throw ConfigError(fmt::format("{}{}{}; it holds {}: wait for it to end, or stop it", dir.string(), kInUse, holder,
                                file.string()));
}

}  // namespace

RunLock::RunLock(const fs::path& dir) : lock_(take(dir)) {}

fs::path RunLock::file_of(const fs::path& dir) {
  // By the directory's real place, so that every name of it (relative, with
  // a trailing '/', through a symbolic link to its folder) finds one lock.
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  if (p.filename().empty() || p == p.root_path())
    throw ConfigError(fmt::format("{}: not a place for a run directory", dir.string()));
  return p.parent_path() / ("." + p.filename().string() + ".lock");
}

bool RunLock::is_refusal(std::string_view message) { return message.find(kInUse) != std::string_view::npos; }

}  // namespace arcmas
