// arcmas diff: where two runs part.
#include <catch2/catch.hpp>

#include <algorithm>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

TEST_CASE("diff of a run with itself says identical and exits 0") {
  TempDir tmp("diff-self");
  const auto run = tmp.path() / "run";
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set duration=1h", scenario("case_iib").string(),
                              scenario("rule_mas").string(), run.string()))
              .exit_code == 0);
  auto r = run_cli(fmt::format("diff {} {}", run.string(), run.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("identical"));
  r = run_cli(fmt::format("diff {} {} --json", run.string(), run.string()));
  CHECK(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.output).at("identical") == true);
  r = run_cli(fmt::format("diff {} {}", run.string(), (tmp.path() / "none").string()));
  CHECK(r.exit_code == 2);
  r = run_cli(fmt::format("diff {} {} --signals T,nope", run.string(), run.string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--signals: 'nope' is not a column"));
}

TEST_CASE("diff of two B runs differing in one answer names that time, that agent and the first signal") {
  TempDir tmp("diff-edit");
  const auto a = tmp.path() / "a";
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set duration=1h", scenario("case_iib").string(),
                              scenario("llm_mas_b").string(), a.string()))
              .exit_code == 0);
  // B: A's directory with tc_heater's answer at t = 1800 s flipped, replayed.
  const auto edited = tmp.path() / "edited";
  std::filesystem::copy(a, edited, std::filesystem::copy_options::recursive);
  std::string text;
  std::istringstream in(read_file(a / "llm" / "calls.jsonl"));
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    if (j.at("t") == 1800 && j.at("agent") == "tc_heater") {
      REQUIRE(nlohmann::json::parse(j.at("response").get<std::string>()).at("mode") == "IDLE");
      j["response"] = R"({"mode":"SATURATED","intensity":100,"rationale":"edited"})";
    }
    text += j.dump() + "\n";
  }
  write_file(edited / "llm" / "calls.jsonl", text);
  const auto b = tmp.path() / "b";
  // The replay stops where the cassette has no answer for the changed state.
  CHECK(run_cli(fmt::format("replay {} --out {} -q", edited.string(), b.string())).exit_code == 1);

  auto r = run_cli(fmt::format("diff {} {}", a.string(), b.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("inputs: the same resolved document"));
  CHECK_THAT(r.output, Catch::Contains("trajectories: first diverge at t = 1800 s in u2"));
  CHECK_THAT(r.output, Catch::Contains("agent tc_heater: first differs at t = 1800 s in mode, proposal"));
  r = run_cli(fmt::format("diff {} {} --json", a.string(), b.string()));
  CHECK(r.exit_code == 1);
  const auto j = nlohmann::json::parse(r.output);
  CHECK(j.at("identical") == false);
  CHECK(j.at("trajectory").at("t") == 1800);
  CHECK(j.at("trajectory").at("signals")[0].at("signal") == "u2");
  REQUIRE(j.at("agents").size() == 1);  // only the edited agent, at or before 1800 s
  CHECK(j.at("agents")[0].at("agent") == "tc_heater");
  CHECK(j.at("metrics").at("T_min").at("a").is_number());
  // Restricted to the CVs, with a tolerance, the first move is later.
  r = run_cli(fmt::format("diff {} {} --signals C,T --tol 1e-9 --json", a.string(), b.string()));
  const auto k = nlohmann::json::parse(r.output);
  CHECK(k.at("trajectory").at("t").get<double>() > 1800);
  // Different inputs are named as such.
  const auto c = tmp.path() / "c";
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set duration=1h --seed 99", scenario("case_iib").string(),
                              scenario("llm_mas_b").string(), c.string()))
              .exit_code == 0);
  r = run_cli(fmt::format("diff {} {}", a.string(), c.string()));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("replace /seed = 99"));
}

namespace {

// Two one-hour Rule-MAS runs on Case IIB, B with cc_1000 idling at 60 %
// instead of 0: at t = 0 its request wins the fan over u0 (50), so u1 and
// its winner part at t = 0, the barn's C and T one sample later. The values
// the checks expect are read from the runs' own files.
struct TwoRuns {
  TempDir tmp{"diff-all"};
  std::filesystem::path a = tmp.path() / "a", b = tmp.path() / "b";
  TwoRuns() {
    const std::string run = fmt::format("run {} {} -q --set duration=1h", scenario("case_iib").string(),
                                        scenario("rule_mas").string());
    REQUIRE(run_cli(fmt::format("{} --out {}", run, a.string())).exit_code == 0);
    REQUIRE(run_cli(fmt::format("{} --out {} --set agents.1.params.u_idle=60", run, b.string())).exit_code == 0);
  }
  CommandResult diff(const std::string& options) const {
    return run_cli(fmt::format("diff {} {} {}", a.string(), b.string(), options));
  }
  // The trajectory's value of @p column in row @p row (0: t = 0).
  static double cell(const std::filesystem::path& run, std::size_t row, const std::string& column) {
    const auto rows = read_csv(run / "trajectory.csv");
    const auto at = std::find(rows.at(0).begin(), rows.at(0).end(), column);
    REQUIRE(at != rows.at(0).end());
    return std::stod(rows.at(row + 1).at(static_cast<std::size_t>(at - rows.at(0).begin())));
  }
  // An agent's first record.
  static nlohmann::json first_record(const std::filesystem::path& run, const std::string& agent) {
    std::istringstream in(read_file(run / "agents" / (agent + ".jsonl")));
    std::string line;
    REQUIRE(std::getline(in, line));
    return nlohmann::json::parse(line);
  }
};

// As diff prints a number.
std::string g10(double v) { return fmt::format("{:.10g}", v); }

}  // namespace

TEST_CASE("diff --all lists every diverging column at its first time and without it only the first") {
  const TwoRuns runs;
  const double u1_a = TwoRuns::cell(runs.a, 0, "u1"), u1_b = TwoRuns::cell(runs.b, 0, "u1");
  const double t_a = TwoRuns::cell(runs.a, 1, "T"), t_b = TwoRuns::cell(runs.b, 1, "T");
  REQUIRE(u1_a == 50);  // u0's
  REQUIRE(u1_b > 50);   // cc_1000's
  REQUIRE(TwoRuns::cell(runs.a, 0, "T") == TwoRuns::cell(runs.b, 0, "T"));
  REQUIRE(t_a != t_b);
  // u1 parts at t = 0, T at t = 2 s: only u1 without --all.
  const std::string first = fmt::format("trajectories: first diverge at t = 0 s in u1 (A 50, B {})\n", g10(u1_b));
  auto r = runs.diff("--signals u1,T");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains(first));
  CHECK_THAT(r.output, !Catch::Contains("T at t ="));
  r = runs.diff("--signals u1,T --all");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains(first + "trajectories: 2 column(s) diverge, each at its first time:\n" +
                                       fmt::format("  u1 at t = 0 s (A 50, B {})\n", g10(u1_b)) +
                                       fmt::format("  T at t = 2 s (A {}, B {})\n", g10(t_a), g10(t_b))));
  auto j = nlohmann::json::parse(runs.diff("--signals u1,T --all --json").output);
  CHECK(j.at("all") == true);
  const auto& cols = j.at("trajectory").at("columns");
  REQUIRE(cols.size() == 2);
  CHECK(cols[0].at("signal") == "u1");
  CHECK(cols[0].at("t") == 0);
  CHECK(cols[0].at("a") == 50);
  CHECK(cols[0].at("b").get<double>() == u1_b);
  CHECK(cols[1].at("signal") == "T");
  CHECK(cols[1].at("t") == 2);
  CHECK(cols[1].at("a").get<double>() == t_a);
  CHECK(cols[1].at("b").get<double>() == t_b);
  CHECK(j.at("trajectory").at("signals").size() == 1);  // the first row's, as without --all
  // Without --all the columns are not there, and only the agent that parts
  // at or before t = 0 is listed; with it, every agent whose log differs.
  j = nlohmann::json::parse(runs.diff("--signals u1,T --json").output);
  CHECK(j.at("all") == false);
  CHECK_FALSE(j.at("trajectory").contains("columns"));
  REQUIRE(j.at("agents").size() == 1);
  CHECK(j.at("agents")[0].at("agent") == "cc_1000");
  CHECK_FALSE(j.at("agents")[0].contains("columns"));
  j = nlohmann::json::parse(runs.diff("--signals u1,T --all --json").output);
  CHECK(j.at("agents").size() == 6);
  // A log's members each at their first record: cc_1000's proposal at
  // t = 0, its mode only at t = 120 s (the first difference stops at the
  // proposal), the orchestrator's winner of u1 as text.
  const auto& cc = j.at("agents")[0];
  REQUIRE(cc.at("agent") == "cc_1000");
  CHECK(cc.at("fields") == nlohmann::json{"proposal"});
  std::map<std::string, nlohmann::json> by_field;
  for (const auto& c : cc.at("columns")) by_field[c.at("field").get<std::string>()] = c;
  REQUIRE(by_field.count("proposal"));
  CHECK(by_field["proposal"].at("t") == 0);
  CHECK(by_field["proposal"].at("line") == 1);
  CHECK(by_field["proposal"].at("a") == TwoRuns::first_record(runs.a, "cc_1000").at("u"));
  CHECK(by_field["proposal"].at("b") == TwoRuns::first_record(runs.b, "cc_1000").at("u"));
  CHECK(by_field["proposal"].at("a") != by_field["proposal"].at("b"));
  REQUIRE(by_field.count("mode"));
  CHECK(by_field["mode"].at("t") == 120);
  CHECK(by_field["mode"].at("line") == 3);
  CHECK(by_field["mode"].at("a") == "ACTIVE");
  CHECK(by_field["mode"].at("b") == "IDLE");
  bool winner = false;
  for (const auto& l : j.at("logs"))
    if (l.at("file") == "orchestrator.jsonl")
      for (const auto& c : l.at("columns"))
        if (c.at("member") == "winners.u1") {
          winner = true;
          CHECK(c.at("line") == 1);
          CHECK(c.at("a") == "u0");
          CHECK(c.at("b") == "cc_1000");
        }
  CHECK(winner);
  r = runs.diff("--all");
  CHECK_THAT(r.output, Catch::Contains("  mode at t = 120 s, line 3 (A \"ACTIVE\", B \"IDLE\")\n"));
  CHECK_THAT(r.output, Catch::Contains("  winners.u1 at t = 0 s, line 1 (A \"u0\", B \"cc_1000\")\n"));
}

TEST_CASE("diff compares and prints a text column of the trajectory as text") {
  const TwoRuns runs;
  for (const char* all : {"", " --all"}) {
    INFO(all);
    auto r = runs.diff(std::string("--signals u1_winner") + all);
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("trajectories: first diverge at t = 0 s in u1_winner (A \"u0\", B \"cc_1000\")"));
    CHECK_THAT(r.output, !Catch::Contains("nan"));
    const auto j = nlohmann::json::parse(runs.diff(std::string("--signals u1_winner --json") + all).output);
    const auto& s = j.at("trajectory").at("signals").at(0);
    CHECK(s.at("a") == "u0");
    CHECK(s.at("b") == "cc_1000");
  }
  // A tolerance applies to numbers only: the winner differs at any --tol.
  auto r = runs.diff("--signals u1_winner --tol 1000 --all");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("  u1_winner at t = 0 s (A \"u0\", B \"cc_1000\")\n"));
}
