// Bad input: one error line naming file, line, column and key; exit code 2;
// and no run directory that looks complete.
#include <catch2/catch.hpp>

#include <sstream>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

struct Outcome {
  CommandResult result;
  std::filesystem::path out;
};

// Writes `text` as a scenario (or architecture) file next to the repository's
// other one, runs it, and returns what happened.
Outcome run_with(const TempDir& tmp, const std::string& scenario_text, const std::string& arch_text,
                 const std::string& extra = "") {
  const auto s = tmp.path() / "scenario.yaml", a = tmp.path() / "arch.yaml";
  write_file(s, scenario_text);
  write_file(a, arch_text);
  Outcome o{{}, tmp.path() / "run"};
  o.result = run_cli(fmt::format("run {} {} --out {} -q {}", s.string(), a.string(), o.out.string(), extra));
  return o;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

void require_bad_input(const Outcome& o, const std::string& where, const std::string& what) {
  INFO(o.result.output);
  CHECK(o.result.exit_code == 2);
  CHECK_THAT(o.result.output, Catch::Contains(where));
  CHECK_THAT(o.result.output, Catch::Contains(what));
  // Exactly one line of error.
  CHECK(std::count(o.result.output.begin(), o.result.output.end(), '\n') == 1);
  CHECK_FALSE(std::filesystem::exists(o.out / "metrics.json"));
  CHECK_FALSE(std::filesystem::exists(o.out));
}

const std::string& base_scenario() {
  static const std::string text = read_file(scenario("case_iib"));
  return text;
}
const std::string& base_arch() {
  static const std::string text = read_file(scenario("arc_mas"));
  return text;
}

}  // namespace

TEST_CASE("malformed YAML") {
  TempDir tmp("bad-yaml");
  auto o = run_with(tmp, replace(base_scenario(), "duration: 74000 s", "duration: [74000 s"), base_arch());
  require_bad_input(o, "scenario.yaml:11:14:", "end of sequence flow not found");
}

TEST_CASE("an unknown key") {
  TempDir tmp("bad-key");
  auto o = run_with(tmp, replace(base_scenario(), "  rtol: 1.0e-7", "  rtoll: 1.0e-7"), base_arch());
  require_bad_input(o, "scenario.yaml:17:3: solver.rtoll", "unknown key 'rtoll'; expected one of atol");
}

TEST_CASE("an unknown key inside a plugin's params") {
  TempDir tmp("bad-param-key");
  auto o = run_with(tmp, replace(base_scenario(), "    UA: 2000", "    UAA: 2000"), base_arch());
  require_bad_input(o, "scenario.yaml:", "plant.params.UAA: unknown key 'UAA'");
}

TEST_CASE("a missing required parameter") {
  TempDir tmp("bad-missing");
  auto o = run_with(tmp, base_scenario(), replace(base_arch(), "params: {cv: T, sp: sp_tc_5,      Kc: -14.02, Ti: 334 s}", "params: {cv: T, sp: sp_tc_5,      Kc: -14.02}"));
  require_bad_input(o, "arch.yaml:7:59: agents[0].params", "missing required key 'Ti'");
}

TEST_CASE("a wrong type") {
  TempDir tmp("bad-type");
  auto o = run_with(tmp, replace(base_scenario(), "seed: 11", "seed: eleven"), base_arch());
  require_bad_input(o, "scenario.yaml:13:1: seed", "expected integer, got \"eleven\"");
}

TEST_CASE("a negative period") {
  TempDir tmp("bad-period");
  auto o = run_with(tmp, replace(base_scenario(), "sample_period: 2 s ", "sample_period: -2 s"), base_arch());
  require_bad_input(o, "scenario.yaml:11:1: sample_period", "must be > 0");
}

TEST_CASE("an unknown plugin") {
  TempDir tmp("bad-plugin");
  auto o = run_with(tmp, base_scenario(), replace(base_arch(), "plugin: pi, mv: u1, period: sample, params: {cv: T, sp: sp_tc_5,", "plugin: pii, mv: u1, period: sample, params: {cv: T, sp: sp_tc_5,"));
  require_bad_input(o, "arch.yaml:7:23: agents[0].plugin", "unknown plugin 'pii'");
  CHECK_THAT(o.result.output, Catch::Contains("available: "));
  CHECK_THAT(o.result.output, Catch::Contains(", pi, "));
}

TEST_CASE("an unknown agent in the chain") {
  TempDir tmp("bad-chain-agent");
  auto o = run_with(tmp, base_scenario(), replace(base_arch(), "- min: [tc_0]", "- min: [tc_7]"));
  require_bad_input(o, "arch.yaml:", "unknown agent 'tc_7'");
  CHECK_THAT(o.result.output, Catch::Contains("orchestrator.params.mvs.u1"));
}

TEST_CASE("an unknown signal in the chain") {
  TempDir tmp("bad-chain-signal");
  auto o = run_with(tmp, base_scenario(), replace(base_arch(), "- init: u0 ", "- init: u00"));
  require_bad_input(o, "arch.yaml:", "unknown signal 'u00'");
}

TEST_CASE("an unknown signal for an agent's CV") {
  TempDir tmp("bad-cv");
  auto o = run_with(tmp, base_scenario(), replace(base_arch(), "params: {cv: T, sp: sp_tc_5,", "params: {cv: Temp, sp: sp_tc_5,"));
  require_bad_input(o, "arch.yaml:7:68: agents[0].params.cv", "unknown signal 'Temp'");
}

TEST_CASE("an override of a key the schema does not allow") {
  TempDir tmp("bad-override");
  auto o = run_with(tmp, base_scenario(), base_arch(), "--set solver.rtoll=1e-9");
  require_bad_input(o, "--set solver.rtoll=1e-9", "unknown key 'rtoll'");
}

TEST_CASE("an override of a plugin parameter goes through that plugin's schema") {
  TempDir tmp("bad-override-plugin");
  auto o = run_with(tmp, base_scenario(), base_arch(), "--set plant.params.Vol=3000");
  require_bad_input(o, "--set plant.params.Vol=3000", "unknown key 'Vol'");
}

TEST_CASE("an existing run directory is refused unless --force") {
  TempDir tmp("exists");
  const auto out = tmp.path() / "run";
  const std::string args = fmt::format("run {} {} --out {} -q --set duration=60", scenario("case_iib").string(),
                                       scenario("arc").string(), out.string());
  // An empty directory (what a kill at start-up used to leave) is reused.
  std::filesystem::create_directories(out);
  REQUIRE(run_cli(args).exit_code == 0);
  auto r = run_cli(args);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("exists"));
  auto forced = run_cli(args + " --force");
  INFO(forced.output);
  CHECK(forced.exit_code == 0);
  CHECK(std::filesystem::exists(out / "metrics.json"));
}

TEST_CASE("overrides reach the run: --set duration and --seed") {
  TempDir tmp("override");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=6000 --seed 5", scenario("case_iib").string(),
                               scenario("arc").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(out / "trajectory.csv");
  CHECK(rows.size() == 1 + 3000);
  CHECK_THAT(read_file(out / "manifest.json"), Catch::Contains("\"seed\": 5"));
}

TEST_CASE("help on every command") {
  for (const char* cmd : {"--help", "run --help", "validate --help", "plot --help", "compare --help", "sweep --help",
                          "collect --help", "replay --help", "diff --help", "resume --help", "check-solver --help",
                          "plugins --help", "describe --help"}) {
    auto r = run_cli(cmd);
    INFO(cmd << "\n"
             << r.output);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("Usage"));
    CHECK_THAT(r.output, Catch::Contains("Exit codes: 0 "));
  }
  // What the help says a command writes or takes is what it does.
  auto collect = run_cli("collect --help");
  INFO(collect.output);
  CHECK_THAT(collect.output, Catch::Contains("report.html"));
  auto check_solver = run_cli("check-solver --help");
  INFO(check_solver.output);
  CHECK_THAT(check_solver.output, Catch::Contains("e.g. --set solver.method=rk4 (repeatable)"));
  auto validate = run_cli("validate --help");
  INFO(validate.output);
  CHECK_THAT(validate.output, Catch::Contains("as run would"));
}

TEST_CASE("validate checks files without running") {
  auto good = run_cli(fmt::format("validate {} {} {}", scenario("case_iib").string(), scenario("arc").string(),
                                  scenario("arc_mas").string()));
  INFO(good.output);
  CHECK(good.exit_code == 0);
  TempDir tmp("validate");
  write_file(tmp.path() / "bad.yaml", replace(base_arch(), "Kc: -0.173, Ti: 387 s}, priority: comfort}\n  - {name: tc_20",
                                              "Kc: -0.173, Ti: 387 s, Kd: 1}, priority: comfort}\n  - {name: tc_20"));
  auto bad = run_cli("validate " + (tmp.path() / "bad.yaml").string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Catch::Contains("bad.yaml:8:116: agents[1].params.Kd"));
  CHECK_THAT(bad.output, Catch::Contains("unknown key 'Kd'"));
  // An LLM backend's keys are checked against the backend plugin's schema.
  const std::string llm = read_file(scenario("llm_mas_b"));
  CHECK(run_cli("validate " + scenario("llm_mas_b").string()).exit_code == 0);
  write_file(tmp.path() / "llm.yaml", replace(llm, "operator: {plugin: emulated}",
                                              "operator: {plugin: emulated, fault_malformd: 0.1}"));
  auto llm_bad = run_cli("validate " + (tmp.path() / "llm.yaml").string());
  CHECK(llm_bad.exit_code == 2);
  CHECK_THAT(llm_bad.output, Catch::Contains("llm_backends.operator.fault_malformd: unknown key 'fault_malformd'"));
}

namespace {

const std::string& llm_arch() {
  static const std::string text = read_file(scenario("llm_mas_b"));
  return text;
}

/** The 1-based line of the first line of @p text that starts with @p prefix. */
int line_of(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  int n = 0;
  for (std::string l; std::getline(in, l);) {
    ++n;
    if (l.rfind(prefix, 0) == 0) return n;
  }
  FAIL("no line starts with " << prefix);
  return 0;
}

/** As require_bad_input, for errors found while the plugins are created:
 *  the emulated backend's warning, said when it is created, may come first. */
void require_bad_llm_input(const Outcome& o, const std::string& where, const std::string& what) {
  INFO(o.result.output);
  CHECK(o.result.exit_code == 2);
  std::istringstream in(o.result.output);
  std::vector<std::string> errors;
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("[warning] emulated: ", 0) == 0) continue;
    errors.push_back(l);
  }
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::Contains(where) && Catch::Contains(what));
  CHECK_FALSE(std::filesystem::exists(o.out));
}

/** The shipped templates copied to @p dir/prompts, the state one replaced by @p state. */
void copy_prompts(const std::filesystem::path& dir, const std::string& state) {
  const auto from = scenario("llm_mas_b").parent_path() / "prompts";
  std::filesystem::create_directories(dir / "prompts");
  for (const char* n : {"operator_system.txt", "operator_identity.txt"})
    write_file(dir / "prompts" / n, read_file(from / n));
  write_file(dir / "prompts" / "operator_state.txt", state);
}

}  // namespace

TEST_CASE("a prompt template that cannot be read is located at its declaration") {
  TempDir tmp("bad-prompt-file");
  // The architecture's paths are relative to the architecture file: there is
  // no prompts/ folder beside this copy.
  auto o = run_with(tmp, base_scenario(), llm_arch());
  const int line = line_of(llm_arch(), "  operator_identity:");
  require_bad_input(o, fmt::format("arch.yaml:{}:3: prompts.operator_identity: prompt template ", line),
                    (tmp.path() / "prompts" / "operator_identity.txt").string() + ": cannot open file");
  // Given with --set, a path is relative to the current directory.
  copy_prompts(tmp.path(), "{{t}}");
  auto set = run_with(tmp, base_scenario(), llm_arch(), "--set prompts.operator_state=no/such/file.txt");
  require_bad_input(set, "--set prompts.operator_state=no/such/file.txt: prompts.operator_state: prompt template ",
                    "no/such/file.txt: cannot open file");
  // The names of the map are identifiers.
  auto name = run_with(tmp, base_scenario(), replace(llm_arch(), "  operator_state: prompts", "  operator-state: prompts"));
  require_bad_input(name, "arch.yaml:", "prompts.operator-state: unknown key 'operator-state'");
}

TEST_CASE("an unknown placeholder in a prompt template is located in the template") {
  TempDir tmp("bad-prompt-placeholder");
  copy_prompts(tmp.path(),
               "CURRENT STATE  (t = {{t}} s)\n"
               "  measurement = {{y:.2f}} {{unit}}\n"
               "  mood        = {{foo}}\n");
  auto o = run_with(tmp, base_scenario(), llm_arch());
  const auto state_file = (tmp.path() / "prompts" / "operator_state.txt").string();
  require_bad_llm_input(o, "arch.yaml:", state_file + ":3:17: unknown placeholder 'foo'; expected one of Ti, abs_v, alpha, ");
  // The agent whose parameters name the template, where they name it.
  CHECK_THAT(o.result.output, Catch::Contains("agents[0].params.prompts.state: "));
  // A format that does not suit the value is caught the same way.
  copy_prompts(tmp.path(), "alpha = {{alpha:d}}\n");
  auto spec = run_with(tmp, base_scenario(), llm_arch());
  require_bad_llm_input(spec, state_file + ":1:9: ", "format ':d' does not suit the number 'alpha'");
  // And a template name the architecture does not declare.
  copy_prompts(tmp.path(), "{{t}}\n");
  auto undeclared = run_with(tmp, base_scenario(), llm_arch(), "--set agents.2.params.prompts.state=operator_mood");
  require_bad_llm_input(undeclared, "agents[2].params.prompts.state", "no prompt template named 'operator_mood'");
  // With the templates beside it, the same architecture runs.
  copy_prompts(tmp.path(), read_file(scenario("llm_mas_b").parent_path() / "prompts" / "operator_state.txt"));
  auto good = run_with(tmp, base_scenario(), llm_arch(), "--set duration=10min");
  INFO(good.result.output);
  CHECK(good.result.exit_code == 0);
  CHECK(run_cli("validate " + (tmp.path() / "arch.yaml").string()).exit_code == 0);
}

TEST_CASE("smart_chain's knobs are checked before the first sample, located") {
  TempDir tmp("e2e-bad-smart");
  const std::string arch = read_file(scenario("smart_mas_rule"));
  auto o = run_with(tmp, base_scenario(), replace(arch, "dwell: 60 s ", "dwell: 700 s "));
  require_bad_input(o, "arch.yaml:", "orchestrator.params.dwell: must lie in [0, 600] s (0: off), got 700");
  TempDir tmp2("e2e-bad-smart-2");
  o = run_with(tmp2, base_scenario(), replace(arch, "window: 5 min", "window: 61 s"));
  require_bad_input(o, "arch.yaml:", "orchestrator.params.trend.window: must be a whole number");
  TempDir tmp3("e2e-bad-smart-3");
  o = run_with(tmp3, base_scenario(), replace(arch, "below: 3, mv: u1", "below: 3, mv: u7"));
  require_bad_input(o, "arch.yaml:", "unknown MV 'u7'; expected one of u1, u2");
}
