// Where the engine finds its arcmas: /proc/self/exe for bin/arcmas, or the
// home a hosting process (the Python module) names with set_engine_home():
// its executable for the workers, its plugin folder first in the search,
// its schema folder, and the installed marker beside its executable. Each
// test case runs in a process of its own (catch_discover_tests), so a home
// set in one is not seen by another.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "base/build_info.hpp"
#include "base/install_layout.hpp"
#include "campaign/runner.hpp"
#include "config/schema_dir.hpp"
#include "plugin/plugin_loader.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using arcmas::test::TempDir;

namespace {

/** A prefix laid out as `cmake --install` lays one out, with or without
 *  the marker, and a home naming it with plugin and schema folders of its own. */
arcmas::EngineHome fake_prefix(const fs::path& root, bool marker) {
  const fs::path bin = root / "bin";
  const fs::path data = (bin / arcmas::build_info::data_dir_from_bin() / "arcmas").lexically_normal();
  const fs::path plugins = (bin / arcmas::build_info::plugin_dir_from_bin()).lexically_normal();
  fs::create_directories(bin);
  fs::create_directories(data / "schemas");
  fs::create_directories(plugins);
  arcmas::test::write_file(bin / "arcmas", "#!/bin/sh\n");
  arcmas::test::write_file(data / "schemas" / "run.schema.json", "{}\n");
  if (marker) arcmas::test::write_file(data / "installed", "installed\n");
  // Named apart from the folders beside the executable, so that the
  // home's own are seen to be the ones used.
  fs::create_directories(root / "named-plugins");
  fs::create_directories(root / "named-schemas");
  return {bin / "arcmas", root / "named-plugins", root / "named-schemas"};
}

bool searches(const arcmas::PluginLoader& loader, const fs::path& dir) {
  const auto& dirs = loader.search_dirs();
  return std::find(dirs.begin(), dirs.end(), fs::path(dir)) != dirs.end();
}

}  // namespace

TEST_CASE("without a home the executable is this process's own") {
  CHECK(arcmas::engine_home() == nullptr);
  CHECK(arcmas::arcmas_executable() == fs::read_symlink("/proc/self/exe"));
  CHECK(arcmas::self_executable() == fs::read_symlink("/proc/self/exe"));
  CHECK_FALSE(arcmas::running_installed());
}

TEST_CASE("a home in a build tree: its executable and folders, the build tree's plugins after them") {
  unsetenv("ARCMAS_SCHEMA_DIR");
  TempDir tmp("home-build");
  const auto home = fake_prefix(tmp.path(), false);
  arcmas::set_engine_home(home);
  REQUIRE(arcmas::engine_home() != nullptr);
  CHECK(arcmas::arcmas_executable() == home.executable);
  CHECK(arcmas::self_executable() == home.executable);
  CHECK(arcmas::executable_dir() == home.executable.parent_path());
  CHECK_FALSE(arcmas::running_installed());
  CHECK(arcmas::schema_dir() == home.schema_dir);
  const arcmas::PluginLoader loader;
  REQUIRE_FALSE(loader.search_dirs().empty());
  CHECK(loader.search_dirs().front() == home.plugin_dir);
  CHECK(searches(loader, arcmas::build_info::build_plugin_dir()));
}

TEST_CASE("an installed home searches its own prefix only") {
  unsetenv("ARCMAS_SCHEMA_DIR");
  unsetenv("ARCMAS_PLUGIN_PATH");
  TempDir tmp("home-installed");
  const auto home = fake_prefix(tmp.path(), true);
  arcmas::set_engine_home(home);
  CHECK(arcmas::running_installed());
  CHECK(arcmas::schema_dir() == home.schema_dir);
  const arcmas::PluginLoader loader;
  CHECK(loader.search_dirs().front() == home.plugin_dir);
  CHECK_FALSE(searches(loader, arcmas::build_info::build_plugin_dir()));
  CHECK_FALSE(searches(loader, arcmas::build_info::install_plugin_dir()));
  // ARCMAS_SCHEMA_DIR still wins over the home's schemas.
  setenv("ARCMAS_SCHEMA_DIR", arcmas::build_info::source_schema_dir(), 1);
  CHECK(arcmas::schema_dir() == fs::path(arcmas::build_info::source_schema_dir()));
  unsetenv("ARCMAS_SCHEMA_DIR");
}
