// The SDK split: the headers that moved out of arcmas/sdk/ (to arcmas/ for
// plugin authors, arcmas/toolkit/ for the shipped plugins' helpers) keep a
// forwarding header at the old path for one release. Each old path still
// compiles (they are all included here) and is one include of where its
// header went, with a comment that says it is deprecated.
#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>
#include <set>
#include <string>

#include "arcmas/sdk/band_mode.hpp"
#include "arcmas/sdk/cassette_format.hpp"
#include "arcmas/sdk/context.hpp"
#include "arcmas/sdk/dumped_json.hpp"
#include "arcmas/sdk/duration.hpp"
#include "arcmas/sdk/json_text.hpp"
#include "arcmas/sdk/llm_failure.hpp"
#include "arcmas/sdk/move_limit.hpp"
#include "arcmas/sdk/params.hpp"
#include "arcmas/sdk/plugin.hpp"
#include "arcmas/sdk/prompt_template.hpp"
#include "arcmas/sdk/regime_rules.hpp"
#include "arcmas/sdk/request_hash.hpp"
#include "arcmas/sdk/schema_defaults.hpp"
#include "arcmas/sdk/signal_value.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

TEST_CASE("every header at an old arcmas/sdk/ path forwards to where it moved, and says so", "[sdk]") {
  const fs::path include = arcmas::test::source_dir() / "engine" / "include";
  const std::set<std::string> author = {"plugin", "params", "context", "duration", "schema_defaults"};
  std::set<std::string> seen;
  for (const auto& entry : fs::directory_iterator(include / "arcmas" / "sdk")) {
    const std::string name = entry.path().stem().string();
    INFO(entry.path().filename().string());
    seen.insert(name);
    const std::string text = arcmas::test::read_file(entry.path());
    const std::string target =
        author.count(name) ? "arcmas/" + name + ".hpp" : "arcmas/toolkit/" + name + ".hpp";
    CHECK(text == "// Deprecated: this header moved to <" + target +
                      ">; this forwarding copy goes in the next release.\n#pragma once\n#include \"" + target +
                      "\"\n");
    CHECK(fs::is_regular_file(include / target));
  }
  CHECK(seen.size() == 15);  // the 15 headers that were under arcmas/sdk/ before the split
}
