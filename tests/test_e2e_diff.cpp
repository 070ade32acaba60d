// arcmas diff: where two runs part.
#include <catch2/catch.hpp>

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
