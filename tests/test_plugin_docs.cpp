// docs/plugins.md is `arcmas describe` run on every shipped plugin, under a
// fixed preamble. This test makes it again and fails when the file in the
// repository differs; ARCMAS_UPDATE_DOCS=1 rewrites the file instead.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace arcmas::test;

namespace {

const char* const kPreamble =
    "# Shipped plugins\n"
    "\n"
    "<!-- Generated from the plugins' own schemas: do not edit. Regenerate with\n"
    "     ARCMAS_UPDATE_DOCS=1 ctest --preset release -R plugin_docs\n"
    "     (tests/test_plugin_docs.cpp fails when this file is out of date). -->\n"
    "\n"
    "Each section below is what `arcmas describe NAME` prints for one plugin\n"
    "shipped with arcmas, read from the JSON Schema the plugin embeds: its kind\n"
    "and version, what it does, and one row per parameter. Nested keys are\n"
    "written `a.b` (a key of an object), `a[]` (the elements of a list) and\n"
    "`a.<key>` (the values of a map whose keys you choose). `(required)` marks\n"
    "a key that must be given; the keys of a list of alternatives (such as a\n"
    "selector chain's stages) are never marked, since each element holds only\n"
    "one of them.\n"
    "\n"
    "Units come from the schema keyword `x-unit`, the one place a unit is\n"
    "stated. \"CV unit\" and \"MV unit\" mean the unit the plant's `describe()`\n"
    "gives that signal or input; \"%\" is a percentage of the MV's range. A\n"
    "`duration` is a number of seconds or a string with its own unit (`ms`,\n"
    "`s`, `min`, `h`, `d`), such as `90 s` or `2 min`. A default is the value an\n"
    "absent key takes; a key with no default and no `(required)` is optional,\n"
    "and its description says what its absence means.\n"
    "\n"
    "`arcmas plugins` lists the plugins an installation can find, shipped or\n"
    "not, and `arcmas describe` works on any of them.\n";

constexpr const char* kKindOrder[] = {"plant", "operator", "orchestrator", "supervisor", "controller", "llm"};

struct Shipped {
  std::size_t kind;
  std::string name;
};

/** Every plugins/<kind>/<folder>/CMakeLists.txt and the name its
 *  arcmas_builtin_plugin() call gives, plants first, then by kind and name. */
std::vector<Shipped> shipped_plugins() {
  std::vector<Shipped> out;
  const std::regex call(R"(arcmas_builtin_plugin\(\s*([A-Za-z0-9_]+))");
  for (std::size_t k = 0; k < std::size(kKindOrder); ++k) {
    const fs::path dir = source_dir() / "plugins" / kKindOrder[k];
    for (const auto& folder : fs::directory_iterator(dir)) {
      const fs::path cml = folder.path() / "CMakeLists.txt";
      if (!fs::exists(cml)) continue;
      std::smatch m;
      const std::string text = read_file(cml);
      REQUIRE(std::regex_search(text, m, call));
      out.push_back({k, m[1]});
    }
  }
  std::sort(out.begin(), out.end(),
            [](const Shipped& a, const Shipped& b) { return std::tie(a.kind, a.name) < std::tie(b.kind, b.name); });
  return out;
}

}  // namespace

TEST_CASE("docs/plugins.md is arcmas describe of every shipped plugin", "[docs][cli]") {
  const auto plugins = shipped_plugins();
  REQUIRE(plugins.size() >= 10);
  std::string args = "describe";
  for (const auto& p : plugins) {
    const fs::path so = binary_dir() / "plugins" / (p.name + ".so");
    INFO(so.string() << " is not built (is it in ARCMAS_SKIP_PLUGINS?)");
    REQUIRE(fs::exists(so));
    args += " '" + so.string() + "'";
  }
  const auto r = run_cli(args + " 2>&1");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string now = std::string(kPreamble) + "\n" + r.output;
  // Every shipped plugin has a section, in order.
  std::size_t at = 0;
  for (const auto& p : plugins) {
    at = now.find("\n## " + p.name + "\n", at);
    INFO(p.name);
    REQUIRE(at != std::string::npos);
  }

  const fs::path file = source_dir() / "docs" / "plugins.md";
  if (const char* update = std::getenv("ARCMAS_UPDATE_DOCS"); update && *update) {
    write_file(file, now);
    WARN("regenerated " << file.string());
    return;
  }
  const std::string recorded = fs::exists(file) ? read_file(file) : std::string();
  INFO("docs/plugins.md is out of date; regenerate it with: ARCMAS_UPDATE_DOCS=1 ctest --preset release -R plugin_docs");
  CHECK(recorded == now);
}
