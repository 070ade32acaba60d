// Input a hostile or careless user may give: every case ends with exit 2,
// one located line, and no run directory, instead of a crash, an
// unlocated error or a silently wrong run.
#include <catch2/catch.hpp>

#include <algorithm>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "codec/compression.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

/** Runs case_iib with @p arch (a repository architecture) and @p extra
 *  arguments, the scenario replaced by @p scenario_text when it is given. */
CommandResult run_case(const TempDir& tmp, const std::string& extra, const std::string& scenario_text = "",
                       const std::string& arch = "arc") {
  auto s = scenario("case_iib");
  if (!scenario_text.empty()) {
    s = tmp.path() / "scenario.yaml";
    write_file(s, scenario_text);
  }
  return run_cli(fmt::format("run {} {} --out {} -q {}", s.string(), scenario(arch).string(),
                             (tmp.path() / "run").string(), extra));
}

void require_bad(const TempDir& tmp, const CommandResult& r, const std::string& what) {
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(what));
  CHECK(lines(r.output) == 1);
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "run"));
}

const std::string& base_scenario() {
  static const std::string text = read_file(scenario("case_iib"));
  return text;
}

}  // namespace

TEST_CASE("a plain scalar of 50 000 digits is read without a stack overflow") {
  const std::string digits(50000, '9');
  const auto doc = arcmas::load_yaml_text("a: " + digits + "\nb: 1." + digits + "e5\n", "f.yaml");
  CHECK(doc.json["a"].is_string());  // beyond a double: kept as written, for the schema to refuse
  CHECK(doc.json["b"].is_number());
  TempDir tmp("long-number");
  require_bad(tmp, run_case(tmp, "--set plant.params.UA=" + digits), "plant.params.UA: expected number");
  require_bad(tmp, run_case(tmp, "", replace(base_scenario(), "seed: 11", "seed: " + digits)),
              "scenario.yaml:13:1: seed: expected integer");
}

TEST_CASE("nested aliases that expand without bound are refused") {
  std::string text = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n";
  for (int i = 1; i < 10; ++i) {
    text += fmt::format("a{}: &a{} [", i, i);
    for (int k = 0; k < 9; ++k) text += fmt::format("{}*a{}", k ? ", " : "", i - 1);
    text += "]\n";
  }
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text(text, "bomb.yaml"),
                      Catch::StartsWith("bomb.yaml:") && Catch::Contains("expands to more than 250000 values"));
  // Long strings repeated through aliases are bounded by their bytes.
  std::string wide = "s: &s " + std::string(100000, 'x') + "\nl: [";
  for (int k = 0; k < 200; ++k) wide += std::string(k ? ", " : "") + "*s";
  wide += "]\n";
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text(wide, "wide.yaml"), Catch::Contains("more than 16 MiB of text"));
  TempDir tmp("alias-bomb");
  require_bad(tmp, run_case(tmp, "", base_scenario() + text), "expands to more than 250000 values");
}

TEST_CASE("non-finite numbers are refused where a number is expected") {
  TempDir tmp("non-finite");
  require_bad(tmp, run_case(tmp, "", replace(base_scenario(), "T: {sigma: 0.1}", "T: {sigma: .nan}")),
              "scenario.yaml:36:7: noise.T.sigma: got .nan; expected a finite number");
  require_bad(tmp, run_case(tmp, "--set plant.params.UA=.inf"), "plant.params.UA: got .inf; expected a finite number");
  require_bad(tmp, run_case(tmp, "--set plant.initial.T=-.inf"), "plant.initial.T: got -.inf");
  require_bad(tmp, run_case(tmp, "--set schedules.u0=.nan"), "schedules.u0: got .nan");
  require_bad(tmp, run_case(tmp, "--set metrics.hours_T_below_0.threshold=.nan"),
              "metrics.hours_T_below_0.threshold: got .nan");
}

TEST_CASE("a plant parameter beyond what the model can hold is refused before the first sample") {
  TempDir tmp("plant-bounds");
  require_bad(tmp, run_case(tmp, "--set plant.params.n_cows=1e308", "", "arc_mas"),
              "plant.params.n_cows: 1e+308 is greater than the maximum 100000");
}

TEST_CASE("a noise sigma so large that a draw would overflow is refused before the first sample") {
  TempDir tmp("noise-bound");
  // The measurement became inf in about one sample of ten and the run went
  // on, its C_max_meas null.
  require_bad(tmp, run_case(tmp, "--set noise.C.sigma=1e308"),
              "--set noise.C.sigma=1e308: noise.C.sigma: 1e+308 is greater than the maximum 1e+300");
  require_bad(tmp, run_case(tmp, "", replace(base_scenario(), "T: {sigma: 0.1}", "T: {sigma: 1e301}")),
              "scenario.yaml:36:7: noise.T.sigma: 1e+301 is greater than the maximum 1e+300");
}

TEST_CASE("a backend name that no llm_backends entry defines is refused at start-up") {
  TempDir tmp("unknown-backend");
  const auto r = run_case(tmp, "--set agents.0.params.backend=operatr", "", "llm_mas_b");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("agents[0].params.backend: no LLM backend named 'operatr'; expected one of operator"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "run"));
  // The default name, when the map has no entry of that name.
  const auto r2 = run_case(tmp, "--set 'llm_backends={other: {plugin: emulated}}'", "", "llm_mas_b");
  INFO(r2.output);
  CHECK(r2.exit_code == 2);
  CHECK_THAT(r2.output, Catch::Contains("agents[0].params.backend: no LLM backend named 'operator'; expected one of other"));
}

TEST_CASE("a bad --seed says what is wrong with what was typed") {
  TempDir tmp("bad-seed");
  require_bad(tmp, run_case(tmp, "--seed \"\""), "error: --seed: the seed is empty");
  require_bad(tmp, run_case(tmp, "--seed -1"), "the seed -1 is negative");
  require_bad(tmp, run_case(tmp, "--seed 18446744073709551616"), "the seed 18446744073709551616 (20 digits) is larger than");
  require_bad(tmp, run_case(tmp, "--seed " + std::string(400, '7')), "(400 digits) is larger than");
  require_bad(tmp, run_case(tmp, "--seed 1.5"), "'1.5' is not a whole number");
  // The schema's integers are signed 64-bit; 2^64 - 1 was checked as -1.
  require_bad(tmp, run_case(tmp, "--seed 18446744073709551615"), "is larger than 9223372036854775807");
  require_bad(tmp, run_case(tmp, "--set seed=18446744073709551615"),
              "seed: 18446744073709551615 is too large; expected an integer of at most 9223372036854775807");
}

TEST_CASE("invalid UTF-8 in a name or a key is located") {
  TempDir tmp("bad-utf8");
  require_bad(tmp, run_case(tmp, "", replace(base_scenario(), "scenario: case_iib", "scenario: case\xff_iib")),
              "scenario.yaml:6:11: scenario: the value is not valid UTF-8 (byte 0xFF at offset 4)");
  require_bad(tmp, run_case(tmp, "", replace(base_scenario(), "  C: {sigma: 15}", "  C\xc3: {sigma: 15}")),
              "scenario.yaml:35:3: noise: a key is not valid UTF-8 (byte 0xC3 at offset 1)");
  CHECK_THROWS_AS(arcmas::load_yaml_text("a: \xed\xa0\x80\n", "f.yaml"), arcmas::ConfigError);  // a surrogate
  CHECK(arcmas::load_yaml_text("a: \xc3\xa9t\xc3\xa9 \xf0\x9f\x90\x84\n", "f.yaml").json["a"] == "\xc3\xa9t\xc3\xa9 \xf0\x9f\x90\x84");
}

TEST_CASE("validate SCENARIO ARCHITECTURE makes the checks run makes") {
  TempDir tmp("validate-pair");
  // Each file alone is valid; together the agent names a backend the map lacks.
  const auto arch = tmp.path() / "arch.yaml";
  write_file(arch, replace(read_file(scenario("llm_mas_b")), "llm_backends:\n  operator: {plugin: emulated}",
                           "llm_backends:\n  other: {plugin: emulated}"));
  std::filesystem::copy(scenario("llm_mas_b").parent_path() / "prompts", tmp.path() / "prompts");
  CHECK(run_cli("validate " + arch.string()).exit_code == 0);
  const auto pair = run_cli(fmt::format("validate {} {}", scenario("case_iib").string(), arch.string()));
  INFO(pair.output);
  CHECK(pair.exit_code == 2);
  CHECK_THAT(pair.output, Catch::Contains("arch.yaml:") && Catch::Contains("no LLM backend named 'operator'"));
  // Read-time checks of the merged document (not in any schema).
  const auto s = tmp.path() / "scenario.yaml";
  write_file(s, replace(base_scenario(), "sample_period: 2 s ", "sample_period: 7 s "));
  const auto period = run_cli(fmt::format("validate {} {}", s.string(), scenario("arc_mas").string()));
  INFO(period.output);
  CHECK(period.exit_code == 2);
  CHECK_THAT(period.output, Catch::Contains("must be a multiple of the sample period"));
  CHECK(lines(period.output) == 1);
}

TEST_CASE("validate FILE alone makes every check that needs only that file") {
  TempDir tmp("validate-alone");
  struct Case {
    std::string file, from, to, what;
  };
  const std::vector<Case> cases = {
      {"scenario.yaml", "sample_period: 2 s ", "sample_period: 0 s ", "sample_period: must be > 0, got \"0 s\""},
      {"scenario.yaml", "duration: 74000 s", "duration: -2000 s", "duration: must be > 0, got \"-2000 s\""},
      {"scenario.yaml", "operator_period: 60 s", "operator_period: 7 s", "must be a multiple of the sample period"},
      {"scenario.yaml", "  T: {sigma: 0.1}", "  Tx: {sigma: 0.1}", "unknown measured signal 'Tx'"},
      {"arch.yaml", "{name: tc_20, ", "{name: tc_5,  ", "duplicate agent name 'tc_5'"},
      {"arch.yaml", "period: sample, params: {cv: T, sp: sp_tc_5,", "period: -60 s,  params: {cv: T, sp: sp_tc_5,",
       "agents[0].period: must be > 0"},
  };
  for (const auto& c : cases) {
    INFO(c.what);
    const bool is_scenario = c.file == "scenario.yaml";
    const auto bad = tmp.path() / c.file;
    const auto good = is_scenario ? scenario("arc_mas") : scenario("case_iib");
    write_file(bad, replace(read_file(is_scenario ? scenario("case_iib") : scenario("arc_mas")), c.from, c.to));
    const auto alone = run_cli("validate " + bad.string());
    const auto run = run_cli(fmt::format("run {} {} --out {} -q", (is_scenario ? bad : good).string(),
                                         (is_scenario ? good : bad).string(), (tmp.path() / "run").string()));
    INFO(alone.output);
    INFO(run.output);
    CHECK(alone.exit_code == 2);
    CHECK(run.exit_code == 2);
    CHECK(lines(alone.output) == 1);
    CHECK_THAT(alone.output, Catch::StartsWith("error: " + bad.string() + ":") && Catch::Contains(c.what));
    CHECK(alone.output == run.output);  // the same located line
    CHECK_FALSE(std::filesystem::exists(tmp.path() / "run"));
  }
  // The shipped files alone are still fine: every scenario and architecture
  // of both plants. An architecture with a supervisor was refused for the
  // scenario's supervisory_period.
  std::size_t files = 0;
  for (const char* plant : {"cowbarn", "quadtank"})
    for (const auto& e : std::filesystem::directory_iterator(source_dir() / "scenarios" / plant)) {
      if (e.path().extension() != ".yaml") continue;
      const auto r = run_cli("validate " + e.path().string());
      INFO(r.output);
      CHECK(r.exit_code == 0);
      ++files;
    }
  CHECK(files >= 20);
}

TEST_CASE("messages say what is wrong") {
  TempDir tmp("messages");
  require_bad(tmp, run_case(tmp, "--set \"duration=1e15 s\""),
              "duration: \"1e15 s\" is beyond the microsecond time base; expected at most 9200000000000 s");
  require_bad(tmp, run_case(tmp, "--set \"duration=1e13 h\""), "is beyond the microsecond time base");
  // 100 000 levels of nesting: yaml-cpp's own message is "bad file".
  std::string deep = base_scenario() + "x: " + std::string(100000, '[') + std::string(100000, ']') + "\n";
  require_bad(tmp, run_case(tmp, "", deep), "nesting is too deep for the YAML parser; expected a flatter document");
  // A stage of the selector chain is a oneOf told apart by its key: the
  // error is that of the form its key chooses, not "unknown key".
  require_bad(tmp, run_case(tmp, "--set 'orchestrator.params.mvs.u1.5={rate_limit: -10}'", "", "arc_mas"),
              "orchestrator.params.mvs.u1[5].rate_limit: -10 must be greater than 0 (exclusive minimum)");
  // A pattern whose description is a plugin's sentence: it read "expected
  // Name of the environment variable holding the API key, sent as ...".
  require_bad(tmp,
              run_case(tmp,
                       "--set llm_backends.operator.plugin=anthropic --set llm_backends.operator.model=m "
                       "--set 'llm_backends.operator.api_key_env=A=B'",
                       "", "llm_mas_b"),
              "llm_backends.operator.api_key_env: \"A=B\" does not match the pattern \"^[A-Za-z_][A-Za-z0-9_]*$\"");
  // One written as a phrase still says what is expected.
  require_bad(tmp, run_case(tmp, "--set 'sample_period=2 fortnights'"),
              "sample_period: expected a duration: seconds as a number, or a string such as");
  // CLI11's own errors, as one line with the prefix every error has.
  const auto missing = run_cli("run no/such/scenario.yaml " + scenario("arc").string());
  INFO(missing.output);
  CHECK(missing.exit_code == 2);
  CHECK(lines(missing.output) == 1);
  CHECK_THAT(missing.output, Catch::StartsWith("error: ") && Catch::Contains("no/such/scenario.yaml"));
  const auto dir = run_cli("validate " + tmp.path().string());
  CHECK(dir.exit_code == 2);
  CHECK(lines(dir.output) == 1);
  CHECK_THAT(dir.output, Catch::StartsWith("error: "));
}

namespace {

namespace fs = std::filesystem;

/** A short complete run of @p arch on case_iib in @p dir, with @p extra arguments. */
fs::path recorded_run(const fs::path& dir, const std::string& arch, const std::string& extra = "") {
  const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=120 {}", scenario("case_iib").string(),
                                     scenario(arch).string(), dir.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return dir;
}

/** The JSON in @p file, edited by @p edit and written back. */
template <class Edit>
void edit_json(const fs::path& file, Edit&& edit) {
  nlohmann::json j = nlohmann::json::parse(read_file(file));
  edit(j);
  write_file(file, j.dump(2));
}

/** One error line naming @p what; an emulated backend's warning may come first. */
void require_one_error(const CommandResult& r, const std::string& what) {
  INFO(r.output);
  CHECK(r.exit_code == 2);
  std::vector<std::string> errors;
  std::istringstream in(r.output);
  for (std::string l; std::getline(in, l);)
    if (l.rfind("[warning] emulated: ", 0) != 0) errors.push_back(l);
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::StartsWith("error: ") && Catch::Contains(what));
}

}  // namespace

TEST_CASE("a prompt name in a hand-edited manifest cannot write outside the replay's scratch folder") {
  TempDir tmp("manifest-prompt-path");
  const auto run = recorded_run(tmp.path() / "llm", "llm_mas_b");
  // A name that climbs out of the scratch folder under the system's temporary
  // directory to tmp/evil(.txt): the schema refuses it as a prompt name, and
  // it must be refused before anything is written under it.
  std::string name;
  for (int i = 0; i < 40; ++i) name += "../";
  name += (tmp.path() / "evil").relative_path().string();
  edit_json(run / "manifest.json", [&](nlohmann::json& m) {
    m["config"]["prompts"][name] = "x.txt";
    m["prompts"].push_back({{"name", name}, {"file", "x.txt"}, {"text", "not a template\n"}});
  });
  for (const char* cmd : {"replay", "resume"}) {
    INFO(cmd);
    const auto r = run_cli(fmt::format("{} {} -q", cmd, run.string()));
    require_one_error(r, (run / "manifest.json").string() + ": config: prompts.");
    CHECK_THAT(r.output, Catch::Contains("unknown key"));
    CHECK_FALSE(fs::exists(tmp.path() / "evil.txt"));
  }
  CHECK_FALSE(fs::exists(tmp.path() / "llm-replay"));
}

TEST_CASE("a manifest member of the wrong type is located, for replay and resume alike") {
  TempDir tmp("manifest-types");
  const auto good = recorded_run(tmp.path() / "good", "arc");
  struct Case {
    std::string name, what;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Case> cases = {
      // resume aborted (an uncaught type_error); replay read past it
      {"status", "status: expected string, got 3", [](nlohmann::json& m) { m["status"] = 3; }},
      // replay ended with exit 1 and the library's message
      {"sha", "plugins[0].sha256: expected string, got 5", [](nlohmann::json& m) { m["plugins"][0]["sha256"] = 5; }},
      {"engine", "engine.name: expected string, got 7", [](nlohmann::json& m) { m["engine"]["name"] = 7; }},
      // were silently dropped
      {"overrides", "overrides[0]: expected string, got 5", [](nlohmann::json& m) { m["overrides"] = {5}; }},
      {"resumes", "resumes: expected array, got \"x\"", [](nlohmann::json& m) { m["resumes"] = "x"; }},
  };
  for (const auto& c : cases) {
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    edit_json(dir / "manifest.json", [&](nlohmann::json& m) {
      c.edit(m);
      m["status"] = m["status"].is_string() ? nlohmann::json("running") : m["status"];
    });
    const std::string before = read_file(dir / "manifest.json");
    for (const char* cmd : {"replay", "resume"}) {
      INFO(c.name << " " << cmd);
      const auto r = run_cli(fmt::format("{} {} -q", cmd, dir.string()));
      require_one_error(r, (dir / "manifest.json").string() + ": " + c.what);
      CHECK(read_file(dir / "manifest.json") == before);
      CHECK_FALSE(fs::exists(tmp.path() / (c.name + "-replay")));
    }
  }
}

namespace {

/** A finished sweep of two short runs in @p out. */
void small_sweep(const fs::path& dir, const fs::path& out) {
  write_file(dir / "campaign.yaml", fmt::format("name: small\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2]\n"
                                                "set: [duration=60]\n",
                                                scenario("case_iib").string(), scenario("arc").string()));
  const auto r = run_cli(fmt::format("sweep {} --out {} -q -j 1", (dir / "campaign.yaml").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
}

}  // namespace

TEST_CASE("collect locates a hand-edited value of the wrong type in the plan or a run's files") {
  TempDir tmp("collect-types");
  const auto good = tmp.path() / "good";
  small_sweep(tmp.path(), good);
  const std::string id = nlohmann::json::parse(read_file(good / "campaign.json"))["runs"][0]["id"];
  struct Case {
    std::string name, file, what;
    std::function<void(nlohmann::json&)> edit;
  };
  // Each ended with exit 1 and the library's unlocated type_error.
  const std::vector<Case> cases = {
      {"seed", "campaign.json", "runs[0].seed: expected integer, got \"x\"", [](nlohmann::json& p) { p["runs"][0]["seed"] = "x"; }},
      {"entry", "campaign.json", "runs[1]: expected object, got 5", [](nlohmann::json& p) { p["runs"][1] = 5; }},
      {"arch", "campaign.json", "runs[0].architecture: expected string, got 5", [](nlohmann::json& p) {
         p["runs"][0]["architecture"] = 5;
       }},
      {"report", "campaign.json", "report[0]: expected string, got 5", [](nlohmann::json& p) { p["report"] = {5}; }},
      {"grid", "campaign.json", "grid: expected array, got 5", [](nlohmann::json& p) { p["grid"] = 5; }},
      {"status", "runs/" + id + "/manifest.json", "status: expected string, got 3", [](nlohmann::json& m) { m["status"] = 3; }},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    edit_json(dir / c.file, c.edit);
    const auto r = run_cli("collect -q " + dir.string());
    require_one_error(r, (dir / c.file).string() + ": " + c.what);
    CHECK_FALSE(fs::exists(dir / "runs.csv"));
  }
}

TEST_CASE("a campaign whose plan is too large to hold is refused before it is expanded") {
  TempDir tmp("campaign-size");
  // 10^8 grid points x 1000 seeds: expanding the plan ran out of memory.
  std::string grid = "grid:\n";
  for (char axis = 'a'; axis < 'i'; ++axis) {
    grid += fmt::format("  {}: [", axis);
    for (int k = 0; k < 10; ++k) grid += fmt::format("{}noise.T.sigma={}", k ? ", " : "", k + 1);
    grid += "]\n";
  }
  const auto campaign = tmp.path() / "campaign.yaml";
  write_file(campaign, fmt::format("name: big\nscenarios: [{}]\narchitectures: [{}]\nseeds: {{count: 1000, "
                                   "campaign_seed: 1}}\n{}",
                                   scenario("case_iib").string(), scenario("arc").string(), grid));
  const auto r = run_cli(fmt::format("sweep {} --out {} -q", campaign.string(), (tmp.path() / "out").string()));
  require_one_error(r, campaign.string() +
                           ":5:1: grid: the plan has 100000000000 runs (1 scenarios x 1 architectures "
                           "x 100000000 grid points x 1000 seeds); a campaign plans at most 100000");
  CHECK_FALSE(fs::exists(tmp.path() / "out"));
}

TEST_CASE("a Slurm option cannot add a line to the batch script") {
  TempDir tmp("slurm-line");
  small_sweep(tmp.path(), tmp.path() / "done");
  const auto campaign = (tmp.path() / "campaign.yaml").string();
  const auto out = tmp.path() / "out";
  const auto time = run_cli(fmt::format("sweep {} --out {} --emit-slurm --time '01:00:00\ntouch {}'", campaign,
                                        out.string(), (tmp.path() / "ran").string()));
  require_one_error(time, "--time: '01:00:00\\x0atouch ");
  const auto partition = run_cli(fmt::format("sweep {} --out {} --emit-slurm --partition 'gpu;reboot'", campaign,
                                             out.string()));
  require_one_error(partition, "--partition: 'gpu;reboot' is not a partition name");
  CHECK_FALSE(fs::exists(out));
  // Legal values still go through.
  const auto ok = run_cli(fmt::format("sweep {} --out {} --emit-slurm --time 2-00:00:00 --partition short,long",
                                      campaign, out.string()));
  INFO(ok.output);
  CHECK(ok.exit_code == 0);
  CHECK_THAT(read_file(out / "slurm" / "sweep.sbatch"), Catch::Contains("#SBATCH --time=2-00:00:00\n"));
}

TEST_CASE("diff locates a hand-edited record or metrics file of the wrong shape") {
  TempDir tmp("diff-shapes");
  const auto good = recorded_run(tmp.path() / "good", "arc_mas");
  // Each ended with exit 2 and the library's unlocated type_error.
  struct Case {
    std::string name, file, text, what;
  };
  const std::vector<Case> cases = {
      {"metrics", "metrics.json", "[1, 2]", "metrics.json:1:1: expected a JSON object, got array"},
      {"record", "agents/tc_5.jsonl", "[1]\n", "agents/tc_5.jsonl:1: expected a JSON object, got array"},
      {"time", "agents/tc_5.jsonl", "{\"t\": \"x\", \"mode\": 5}\n", "agents/tc_5.jsonl:1: t: expected a number, got \"x\""},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    write_file(dir / c.file, c.text);
    require_one_error(run_cli(fmt::format("diff {} {}", dir.string(), good.string())), dir.string() + "/" + c.what);
  }
}

TEST_CASE("a compressed output whose bytes were changed is refused by diff, replay and resume, not read as rows") {
  TempDir tmp("damaged-compressed");
  for (const std::string codec : {"gzip", "zstd"}) {
    INFO(codec);
    const std::string file = codec == "gzip" ? "trajectory.csv.gz" : "trajectory.csv.zst";
    const auto good = recorded_run(tmp.path() / ("good-" + codec), "arc",
                                   "--set duration=3600 --set outputs.compression=" + codec);
    const auto bad = tmp.path() / ("bad-" + codec);
    fs::copy(good, bad, fs::copy_options::recursive);
    std::string bytes = read_file(bad / file);
    REQUIRE(bytes.size() > 1000);
    bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0xff);
    write_file(bad / file, bytes);
    // diff read the changed bytes as rows and reported a divergence in
    // them ("B nan"); replay ran to the end and then failed with exit 1.
    const std::string what = (bad / file).string() + ": byte ";
    require_one_error(run_cli(fmt::format("diff {} {}", bad.string(), good.string())), what);
    const auto out = tmp.path() / ("replay-" + codec);
    const auto r = run_cli(fmt::format("replay {} --out {}", bad.string(), out.string()));
    require_one_error(r, what);
    CHECK_THAT(r.output, Catch::Contains("damaged " + codec + " data"));
    CHECK_FALSE(fs::exists(out));
    // The intact run still replays.
    CHECK(run_cli(fmt::format("replay {} --out {}", good.string(), out.string())).exit_code == 0);

    // A killed run, made by hand: the manifest back to "running", the
    // trajectory's first 1000 rows as one stream flushed every 50 rows and
    // never ended; then a stretch of bytes overwritten.
    const auto killed = tmp.path() / ("killed-" + codec);
    fs::copy(good, killed, fs::copy_options::recursive);
    fs::remove(killed / "metrics.json");
    edit_json(killed / "manifest.json", [](nlohmann::json& m) { m["status"] = "running"; });
    const auto c = codec == "gzip" ? arcmas::Compression::gzip : arcmas::Compression::zstd;
    std::istringstream rows(arcmas::decode_text(read_file(good / file), c).text);
    arcmas::StreamEncoder enc(c);
    std::string stream, block, flushed;
    std::string line;
    for (int n = 1; n <= 1001 && std::getline(rows, line); ++n) {
      block += line + "\n";
      if (n % 50 == 0) {
        enc.encode(block.data(), block.size(), flushed);
        stream += flushed;
        block.clear();
      }
    }
    stream.replace(stream.size() / 2, 64, std::string(64, '\xff'));
    write_file(killed / file, stream);
    const bool stops_decoder = !arcmas::decode_text(stream, c).damage.empty();
    const auto before = read_tree(killed);
    const auto r2 = run_cli("resume " + killed.string());
    if (stops_decoder) {
      // resume ended with exit 1 and no location.
      require_one_error(r2, (killed / file).string() + ": byte ");
      CHECK(read_tree(killed) == before);
    } else {
      // zstd decodes these bytes without complaint, to other text, and the
      // frame's checksum that would catch them is not written yet. Either
      // the kept lines hold some of that text, and the re-execution differs
      // from them, or they end before it, and it is cut and written anew.
      INFO(r2.output);
      if (r2.exit_code == 0) {
        CHECK(arcmas::decode_text(read_file(killed / file), c).text ==
              arcmas::decode_text(read_file(good / file), c).text);
      } else {
        CHECK(r2.exit_code == 1);
        CHECK_THAT(r2.output, Catch::Contains("resume refused: " + file + ":"));
      }
    }
    CHECK((stops_decoder || codec == "zstd"));  // gzip's decoder stops on these bytes
  }
}

TEST_CASE("a device that never ends is refused as an input file, not read until memory runs out") {
  TempDir tmp("endless-file");
  // validate and run read /dev/zero until memory ran out.
  require_one_error(run_cli("validate /dev/zero"), "/dev/zero: more than 64 MiB; expected a text file");
  const auto r = run_cli(fmt::format("run /dev/zero {} --out {} -q", scenario("arc").string(),
                                     (tmp.path() / "run").string()));
  require_bad(tmp, r, "error: /dev/zero: more than 64 MiB");
}

TEST_CASE("plot names the file of a run directory it cannot decode or whose records are of the wrong type") {
  if (python_with_matplotlib().empty()) {
    skip_test("python3-matplotlib is not installed; plot's input checks are not exercised");
    return;
  }
  TempDir tmp("plot-input");
  const auto good = recorded_run(tmp.path() / "good", "arc_mas");
  struct Case {
    std::string name, file, text, what;
  };
  // Each ended with a Python traceback (exit 1), or a message naming no file.
  const std::vector<Case> cases = {
      {"manifest", "manifest.json", "{\"config\": \xff}", "manifest.json:1:12: not JSON"},
      {"gzip", "trajectory.csv.gz", "not gzip at all", "trajectory.csv.gz: byte 2: incorrect header check: damaged gzip data"},
      {"time", "agents/tc_5.jsonl", "{\"t\": \"x\"}\n", "agents/tc_5.jsonl:1: t: expected a number, got \"x\""},
      {"mode", "agents/tc_5.jsonl", "{\"t\": 0, \"mode\": 5}\n", "agents/tc_5.jsonl:1: mode: expected a string, got 5"},
      {"row", "trajectory.csv", "t,T\n0,1\nx,2\n", "trajectory.csv:3:1: t: expected a number, got \"x\""},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    if (c.name == "gzip") fs::remove(dir / "trajectory.csv");
    write_file(dir / c.file, c.text);
    const auto r = run_cli(fmt::format("plot {} --out {}", dir.string(), (tmp.path() / (c.name + "-fig")).string()));
    require_one_error(r, dir.string() + "/" + c.what);
    CHECK_FALSE(fs::exists(tmp.path() / (c.name + "-fig")));
  }
}

TEST_CASE("plot reads a killed run's compressed trajectory as far as it goes, and refuses changed bytes") {
  if (python_with_matplotlib().empty()) {
    skip_test("python3-matplotlib is not installed; plot's reading of compressed files is not exercised");
    return;
  }
  TempDir tmp("plot-compressed");
  for (const std::string codec : {"gzip", "zstd"}) {
    INFO(codec);
    const std::string file = codec == "gzip" ? "trajectory.csv.gz" : "trajectory.csv.zst";
    const auto good = recorded_run(tmp.path() / ("good-" + codec), "arc",
                                   "--set duration=3600 --set outputs.compression=" + codec);
    const std::string bytes = read_file(good / file);
    REQUIRE(bytes.size() > 1000);
    // Cut short, as a kill leaves it: plot failed with "Compressed file
    // ended before the end-of-stream marker was reached". (Under a manifest
    // that says complete the same file is damage: test_e2e_readers.)
    const auto torn = tmp.path() / ("torn-" + codec);
    fs::copy(good, torn, fs::copy_options::recursive);
    write_file(torn / file, bytes.substr(0, bytes.size() * 6 / 10));
    edit_json(torn / "manifest.json", [](nlohmann::json& m) { m["status"] = "running"; });
    fs::remove(torn / "metrics.json");
    const auto fig = tmp.path() / ("torn-fig-" + codec);
    const auto r = run_cli(fmt::format("plot {} --out {}", torn.string(), fig.string()));
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(fs::exists(fig / "overlay.png"));
    // One byte changed: refused by name, nothing written.
    const auto bad = tmp.path() / ("bad-" + codec);
    fs::copy(good, bad, fs::copy_options::recursive);
    std::string changed = bytes;
    changed[changed.size() / 2] = static_cast<char>(changed[changed.size() / 2] ^ 0xff);
    write_file(bad / file, changed);
    const auto bad_fig = tmp.path() / ("bad-fig-" + codec);
    const auto refused = run_cli(fmt::format("plot {} --out {}", bad.string(), bad_fig.string()));
    require_one_error(refused, (bad / file).string() + ": byte ");
    CHECK_THAT(refused.output, Catch::Contains(": damaged " + codec + " data"));
    CHECK_FALSE(fs::exists(bad_fig));
  }
}

TEST_CASE("a --plugin-path folder that does not exist is refused, not searched in silence") {
  TempDir tmp("plugin-path");
  const auto missing = (tmp.path() / "nosuch").string();
  // Both listed the plugins found elsewhere and ended with exit 0.
  require_one_error(run_cli("plugins --plugin-path " + missing), "--plugin-path: Directory does not exist: " + missing);
  require_one_error(run_cli("describe cowbarn --plugin-path " + missing),
                    "--plugin-path: Directory does not exist: " + missing);
  CHECK(run_cli("plugins --plugin-path " + tmp.path().string()).exit_code == 0);
}

TEST_CASE("a value of a manifest's document that the run's own checks refuse names the manifest") {
  TempDir tmp("manifest-read-checks");
  const auto good = recorded_run(tmp.path() / "good", "arc");
  // Each was one line naming the key alone: no file.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"sample_period", "config: sample_period: must be > 0, got 0"},
      {"duration", "config: duration: 1e+300 is beyond the microsecond time base"},
  };
  for (const auto& [key, what] : cases) {
    INFO(key);
    const auto dir = tmp.path() / key;
    fs::copy(good, dir, fs::copy_options::recursive);
    edit_json(dir / "manifest.json", [&](nlohmann::json& m) { m["config"][key] = key == "duration" ? 1e300 : 0.0; });
    for (const char* cmd : {"replay", "resume"}) {
      INFO(cmd);
      require_one_error(run_cli(fmt::format("{} {} -q", cmd, dir.string())), (dir / "manifest.json").string() + ": " + what);
    }
    CHECK_FALSE(fs::exists(tmp.path() / (key + "-replay")));
  }
}

TEST_CASE("compare --seeds given empty is refused, not taken for the scenario's seed") {
  TempDir tmp("compare-empty-seeds");
  const auto out = tmp.path() / "cmp";
  // It ran the scenario's seed and ended with exit 0.
  const auto r = run_cli(fmt::format("compare {} {} --seeds '' --set duration=60 --out {} -q", scenario("case_iib").string(),
                                     scenario("arc").string(), out.string()));
  require_one_error(r, "--seeds '': an empty list");
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("a scenario name with a '/' cannot place the default run directory outside runs/") {
  TempDir tmp("default-out-name");
  const auto cwd = tmp.path() / "a" / "b";
  fs::create_directories(cwd);
  auto in_cwd = [&](const std::string& args) {
    return run_command(fmt::format("cd {} && {} {}", cwd.string(), cli_path().string(), args));
  };
  // runs/../../../escaped-arc-11 was written, three folders up from runs/.
  const auto run = in_cwd(fmt::format("run {} {} -q --set duration=60 --set scenario=../../../escaped",
                                      scenario("case_iib").string(), scenario("arc").string()));
  require_one_error(run,
                    "--set scenario=../../../escaped: scenario: '../../../escaped' holds a '/' and would place "
                    "the default output directory runs/<scenario>-<architecture>-<seed> outside runs/");
  const auto compare = in_cwd(fmt::format("compare {} {} -q --set duration=60 --set scenario=../../x",
                                          scenario("case_iib").string(), scenario("arc").string()));
  require_one_error(compare, "scenario: '../../x' holds a '/'");
  CHECK(read_tree(tmp.path()).empty());
  CHECK_FALSE(fs::exists(cwd / "runs"));
  // With --out the name is only a name.
  const auto out = in_cwd(fmt::format("run {} {} -q --set duration=60 --set scenario=a/b --out here",
                                      scenario("case_iib").string(), scenario("arc").string()));
  INFO(out.output);
  CHECK(out.exit_code == 0);
  CHECK(fs::exists(cwd / "here" / "metrics.json"));
}

TEST_CASE("a window on a metric kind that has none is refused, not ignored") {
  TempDir tmp("metric-window");
  // T_min was the whole run's minimum, the window silently ignored.
  require_bad(tmp, run_case(tmp, "--set metrics.T_min.from=3600"),
              "--set metrics.T_min.from=3600: metrics.T_min.from: a 'min' metric covers the whole run; only "
              "overshoot and settling_time take 'from' and 'to'");
  require_bad(tmp, run_case(tmp, "--set 'metrics.heat={kind: energy, signal: u2, power: 50000, to: 60 s}'"),
              "metrics.heat.to: a 'energy' metric covers the whole run");
}

TEST_CASE("a key that a metric's kind does not read is refused, not ignored") {
  TempDir tmp("metric-keys");
  // Each ran, the key without effect on the value.
  require_bad(tmp, run_case(tmp, "--set metrics.C_max.threshold=1000"),
              "--set metrics.C_max.threshold=1000: metrics.C_max.threshold: a 'max' metric takes no 'threshold'; it "
              "takes on, signal");
  require_bad(tmp, run_case(tmp, "--set metrics.iae_C.scale=2"),
              "metrics.iae_C.scale: a 'iae' metric takes no 'scale'; it takes on, ref, signal");
  require_bad(tmp, run_case(tmp, "--set 'metrics.n={kind: switches, mv: u1, on: measured}'"),
              "metrics.n.on: a 'switches' metric takes no 'on'; it takes mv");
  require_bad(tmp, run_case(tmp, "", replace(base_scenario(), "C_max: {kind: max, signal: C}", "C_max: {kind: max, signal: C, ref: 1000}")),
              "scenario.yaml:68:33: metrics.C_max.ref: a 'max' metric takes no 'ref'");
  // The keys a kind reads, given explicitly, still run.
  const auto ok = run_case(tmp, "--set duration=60 --set metrics.C_max.on=truth --set metrics.iae_C.ref=900");
  INFO(ok.output);
  CHECK(ok.exit_code == 0);
}

TEST_CASE("the progress line counts a long warm-up as such, not as negative hours") {
  TempDir tmp("warmup-progress");
  // A warm-up of about eight months of simulated time: a few seconds here.
  const auto r = run_cli(fmt::format("run {} {} --out {} --set duration=60 --set 'warmup=2e7 s'",
                                     scenario("case_iib").string(), scenario("arc").string(),
                                     (tmp.path() / "run").string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // It printed lines such as "simulated -2225.28 h of 0.02 h (-13351680 %)".
  CHECK_THAT(r.output, !Catch::Contains("simulated -"));
  if (r.output.find("warm-up: simulated ") == std::string::npos) {
    WARN("the warm-up took less than a second: no progress line to check");
  } else {
    // Each line ends with the time left for the whole run, warm-up included.
    const std::regex line(R"(warm-up: simulated [0-9.]+ h of 5555\.56 h \([0-9]+ %\), ETA ([0-9]+:)?[0-9]+:[0-9]{2})");
    CHECK(std::regex_search(r.output, line));
  }
}
