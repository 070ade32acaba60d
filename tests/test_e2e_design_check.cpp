// arcmas design check through the real CLI: every shipped architecture on
// its scenario passes; a mistake seeded into a copy of a shipped one is found
// by its rule at its file:line:col; bad input is one located line, exit 2.
#include <catch2/catch.hpp>

#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using arcmas::test::read_file;
using arcmas::test::run_cli;
using arcmas::test::scenario;
using arcmas::test::TempDir;
using arcmas::test::write_file;
using Catch::Matchers::Contains;

namespace {

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

/** "file:line:col" of the first occurrence of @p at within the first line of
 *  @p text that contains @p line (both 1-based). */
std::string where(const std::filesystem::path& file, const std::string& text, const std::string& line,
                  const std::string& at) {
  std::istringstream in(text);
  int n = 0;
  for (std::string l; std::getline(in, l);) {
    ++n;
    const auto found = l.find(line);
    if (found == std::string::npos) continue;
    const auto col = l.find(at, found);
    REQUIRE(col != std::string::npos);
    return fmt::format("{}:{}:{}", file.string(), n, col + 1);
  }
  FAIL("no line contains " << line);
  return "";
}

/** The lines of @p output that are findings of a severity (not log lines). */
std::vector<std::string> findings_of(const std::string& output, const std::string& severity) {
  std::vector<std::string> out;
  std::istringstream in(output);
  for (std::string l; std::getline(in, l);)
    if (l.find(": " + severity + ": ") != std::string::npos && l.rfind("[", 0) != 0) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("design check reports no error and no warning on any shipped architecture", "[design]") {
  struct Pair {
    std::string scenario, architecture, plant;
    bool network;
  };
  std::vector<Pair> pairs;
  for (const char* a : {"arc_mas", "rule_mas", "rule_mas_2s", "llm_mas_b", "llm_mas_c", "smart_mas_rule",
                        "smart_mas_scheduled"})
    pairs.push_back({"case_iib", a, "cowbarn", true});
  for (const char* a : {"arc", "monolith_d"}) pairs.push_back({"case_iib", a, "cowbarn", false});
  for (const char* point : {"minphase", "nonminphase"}) {
    for (const char* kind : {"_pi", "_override", "_rule", "_llm"})
      pairs.push_back({point, std::string(point) + kind, "quadtank", true});
    pairs.push_back({point, std::string(point) + "_controller", "quadtank", false});
  }
  for (const char* kind : {"_pi", "_override", "_rule", "_llm"})
    pairs.push_back({"overflow", std::string("nonminphase") + kind, "quadtank", true});
  pairs.push_back({"nmp_step", "open_loop", "quadtank", true});

  for (const auto& p : pairs) {
    INFO(p.scenario << " + " << p.architecture);
    const auto r = run_cli(fmt::format("design check {} {}", scenario(p.scenario, p.plant).string(),
                                       scenario(p.architecture, p.plant).string()));
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Contains(": 0 errors, 0 warnings, "));
    CHECK(findings_of(r.output, "error").empty());
    CHECK(findings_of(r.output, "warning").empty());
    if (!p.network) {
      CHECK_THAT(r.output, Contains("with no selector network: the network rules do not apply"));
      continue;
    }
    // The rules that need the linear model ran on the plant's model (none
    // is listed as not checked), and the shipped agents declare their
    // priorities, so that rule ran.
    CHECK_THAT(r.output, !Contains("not checked"));
    if (p.architecture != "open_loop") CHECK_THAT(r.output, !Contains("no agent declares a priority"));
  }
}

TEST_CASE("design check --json gives the same findings for tools", "[design]") {
  const auto r = run_cli(fmt::format("design check {} {} --json", scenario("case_iib").string(),
                                     scenario("arc_mas").string()));
  REQUIRE(r.exit_code == 0);
  const auto out = nlohmann::json::parse(r.output);
  CHECK(out.at("errors") == 0);
  CHECK(out.at("warnings") == 0);
  // One note: the PI agents' direction is their gain's sign, not read.
  REQUIRE(out.at("findings").size() == 1);
  const auto& f = out.at("findings").at(0);
  CHECK(f.at("severity") == "note");
  CHECK(f.at("rule") == "selector-direction");
  CHECK(f.at("file") == scenario("arc_mas").string());
  CHECK(f.at("line").get<int>() > 0);
}

TEST_CASE("design check finds each mistake seeded into a shipped architecture, where it is", "[design]") {
  TempDir tmp("design-check");
  const std::string rule_mas = read_file(scenario("rule_mas"));
  const std::string case_iib = scenario("case_iib").string();
  struct Seed {
    std::string name;
    std::string text;  // the edited architecture
    std::string rule, severity;
    std::string line, at;  // where the finding must be: a line containing `line`, at `at` in it
    int exit_code;
  };
  const std::string swapped =
      replaced(replaced(rule_mas, "        - min: [tc_5]\n", "        - min: [tc_X]\n"), "        - min: [tc_0]\n",
               "        - min: [tc_5]\n");
  const std::vector<Seed> seeds = {
      {"missing clip", replaced(rule_mas, "        - max: [cc_3000]\n        - clip: [0, 100]\n", "        - max: [cc_3000]\n"),
       "final-clip", "warning", "      u1:", "u1", 0},
      {"clip outside the MV's range", replaced(rule_mas, "clip: [0, 100]", "clip: [0, 120]"), "final-clip", "error",
       "- clip: [0, 120]", "clip", 1},
      {"wrong selector type", replaced(rule_mas, "- min: [tc_5]", "- max: [tc_5]"), "selector-direction", "error",
       "- max: [tc_5]", "tc_5", 1},
      {"swapped priority (the freeze guard first, tc_5 in its place)", replaced(swapped, "- min: [tc_X]", "- min: [tc_0]"),
       "priority-order", "error", "- min: [tc_0]", "tc_0", 1},
      {"unreachable element (a MAX stage at 30..100 % before a MIN stage at 0..20 %)",
       replaced(replaced(rule_mas, "sp: sp_cc_1000,   constraint: upper, u_idle: 0,", "sp: sp_cc_1000,   constraint: upper, u_idle: 30,"),
                "sp: sp_tc_0,      constraint: lower, u_idle: 100,", "sp: sp_tc_0,      constraint: lower, u_idle: 20,"),
       "unreachable", "error", "- max: [cc_1000, tc_20]", "cc_1000", 1},
      {"agent in no stage", replaced(rule_mas, "- max: [cc_1000, tc_20]", "- max: [cc_1000]"), "unused-agent",
       "warning", "  - {name: tc_20,", "{name", 0},
      {"constraint the wrong way round for its MV", replaced(rule_mas, "sp: sp_tc_5,      constraint: lower", "sp: sp_tc_5,      constraint: upper"),
       "gain-consistency", "error", "  - {name: tc_5,", "{name", 1},
      {"wrong gain sign (the heater's guard told it defends an upper limit)",
       replaced(rule_mas, "sp: sp_tc_heater, constraint: lower", "sp: sp_tc_heater, constraint: upper"), "gain-sign",
       "error", "  - {name: tc_heater,", "{name", 1},
      {"a rate limit slower than the loop (cc_1000 at 1 %/min; tau_C about 390 s asks 3.8)",
       replaced(rule_mas, "pb: 100, rate_max: 10,", "pb: 100, rate_max: 1,"), "rate-vs-tau", "warning",
       "pb: 100, rate_max: 1,", "rate_max", 0},
      {"an agent on an MV that cannot move its CV (the heater on CO2)",
       replaced(rule_mas, "params: {cv: T, sp: sp_tc_heater,", "params: {cv: C, sp: sp_cc_1000,"), "mv-moves-cv",
       "error", "  - {name: tc_heater,", "mv:", 1},
  };
  int k = 0;
  for (const auto& s : seeds) {
    INFO(s.name);
    const auto file = tmp.path() / fmt::format("seed{}.yaml", k++);
    write_file(file, s.text);
    const auto r = run_cli(fmt::format("design check {} {}", case_iib, file.string()));
    INFO(r.output);
    CHECK(r.exit_code == s.exit_code);
    const std::string expected = fmt::format("{}: {}: {}: ", where(file, s.text, s.line, s.at), s.severity, s.rule);
    CHECK_THAT(r.output, Contains(expected));
    // The mistake is the only error or warning of its rule's kind... except
    // that an unreachable MAX stage takes the elements before it along.
    std::size_t found = 0;
    for (const auto& line : findings_of(r.output, s.severity)) found += line.find(": " + s.rule + ": ") != std::string::npos;
    if (s.rule != "unreachable") CHECK(found == 1);
  }
}

TEST_CASE("design check: a PI agent whose Kc has the wrong sign is found at its Kc", "[design]") {
  TempDir tmp("design-check-pi");
  const std::string arc_mas = read_file(scenario("arc_mas"));
  // The heater loop told Kc -18.08: more heater raises T, so its feedback
  // would be positive.
  const std::string text = replaced(arc_mas, "Kc: 18.08,", "Kc: -18.08,");
  const auto file = tmp.path() / "wrong_kc.yaml";
  write_file(file, text);
  const auto r = run_cli(fmt::format("design check {} {}", scenario("case_iib").string(), file.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Contains(where(file, text, "Kc: -18.08,", "Kc") + ": error: gain-sign: 'tc_heater' has Kc -18.08"));
  CHECK(findings_of(r.output, "error").size() == 1);
  // The shipped file's six loops all agree with the plant.
  const auto ok = run_cli(fmt::format("design check {} {}", scenario("case_iib").string(), scenario("arc_mas").string()));
  CHECK(ok.exit_code == 0);
  CHECK_THAT(ok.output, !Contains("gain-sign: '"));
}

TEST_CASE("design check and validate judge a final clip by the same code", "[design]") {
  TempDir tmp("design-check-clip");
  const auto file = tmp.path() / "wide.yaml";
  write_file(file, replaced(read_file(scenario("arc_mas")), "clip: [0, 100]", "clip: [-5, 100]"));
  const std::string message = "the final clip of 'u1' is [-5, 100], outside the plant's range 0 to 100 %";
  const auto check = run_cli(fmt::format("design check {} {}", scenario("case_iib").string(), file.string()));
  CHECK(check.exit_code == 1);
  CHECK_THAT(check.output, Contains("error: final-clip: " + message));
  const auto validate = run_cli(fmt::format("validate {} {}", scenario("case_iib").string(), file.string()));
  CHECK(validate.exit_code == 2);
  CHECK_THAT(validate.output, Contains("orchestrator.params.mvs.u1[5].clip: " + message));
}

TEST_CASE("design check: bad input is one located line and exit 2", "[design]") {
  TempDir tmp("design-check-bad");
  // A file that is not there.
  const auto missing = tmp.path() / "nope.yaml";
  auto r = run_cli(fmt::format("design check {} {} ", scenario("case_iib").string(), missing.string()));
  CHECK(r.exit_code == 2);
  CHECK(r.output == fmt::format("error: {}: cannot open file\n", missing.string()));
  // The barn's agents on the quadruple tank: its plant has no u1.
  const std::string rule_mas = read_file(scenario("rule_mas"));
  const auto arch = tmp.path() / "rule_mas.yaml";
  write_file(arch, rule_mas);
  r = run_cli(fmt::format("design check {} {} ", scenario("minphase", "quadtank").string(),
                          arch.string()));
  CHECK(r.exit_code == 2);
  CHECK(r.output == fmt::format("error: {}: agents[0].mv: unknown MV 'u1'; plant 'quadtank' has v1, v2\n",
                                where(arch, rule_mas, "  - {name: tc_5,", "mv: u1")));
  // Only one of the two files.
  r = run_cli("design check " + scenario("case_iib").string());
  CHECK(r.exit_code == 2);
}
