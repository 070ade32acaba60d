// The host log on stderr: one logger, "[warning] <plugin>: ..." for what
// plugins report, "[arcmas] ..." for information, and -q / -v choosing how
// much of it is shown.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;
using Catch::Contains;

namespace {

// A short run whose LLM backend (the emulated stand-in) warns at start-up.
CommandResult run_b(const TempDir& tmp, const std::string& before, const std::string& after) {
  return run_cli(fmt::format("{} run {} {} --out {} --force --set duration=60 {}", before,
                             scenario("case_iib").string(), scenario("llm_mas_b").string(),
                             (tmp.path() / "run").string(), after));
}

}  // namespace

TEST_CASE("plugin warnings keep their form and survive -q") {
  TempDir tmp("log-quiet");
  const auto r = run_b(tmp, "", "-q");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("[warning] emulated: backend 'operator' is the emulated stand-in"));
  CHECK_THAT(r.output, !Contains("[arcmas]") && !Contains("[debug]"));
}

TEST_CASE("verbose (-v) adds debug lines, before or after the subcommand") {
  TempDir tmp("log-verbose");
  for (const auto& [before, after] : {std::pair{"-v", ""}, std::pair{"", "--verbose"}}) {
    const auto r = run_b(tmp, before, after);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Contains("[debug] run of scenario 'case_iib'"));
    CHECK_THAT(r.output, Contains("[warning] emulated: "));
  }
  const auto plain = run_b(tmp, "", "");
  REQUIRE(plain.exit_code == 0);
  CHECK_THAT(plain.output, !Contains("[debug]"));
}

TEST_CASE("quiet and verbose (-q, -v) exclude each other") {
  TempDir tmp("log-both");
  const auto r = run_b(tmp, "-q", "-v");
  CHECK(r.exit_code == 2);
}
