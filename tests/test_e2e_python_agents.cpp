// Operator agents written in Python (the python operator), through the real
// CLI on real YAML: a Python rule agent reproduces Rule-MAS on Case IIB byte
// for byte, a Python agent that asks the emulated backend replays byte for
// byte, hostile agents fall through and the run completes, and one slower
// than its max_wall_s fails the run at that key's line.
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::filesystem::path examples(const std::string& file) { return source_dir() / "examples" / "python_agents" / file; }
std::filesystem::path test_agents(const std::string& file) {
  return source_dir() / "plugins" / "operator" / "python" / "tests" / "agents" / file;
}

std::size_t lines_of(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace

TEST_CASE("a Python rule agent gives Rule-MAS's trajectory on Case IIB, byte for byte") {
  TempDir tmp("python-rule");
  const auto native = tmp.path() / "rule_mas";
  const auto python = tmp.path() / "rule_mas_python";
  auto r = run_cli(fmt::format("run {} {} --out {} -q", scenario("case_iib").string(), scenario("rule_mas").string(),
                               native.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = run_cli(fmt::format("run {} {} --out {} -q", scenario("case_iib").string(), examples("rule_mas_python.yaml").string(),
                          python.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string a = read_file(native / "trajectory.csv");
  const std::string b = read_file(python / "trajectory.csv");
  CHECK(lines_of(a) == 74000 / 2 + 1);  // a header and t = 0, 2, ..., 73998 s
  CHECK(a == b);
  // The same numbers, and the agents' own counts: every poll answered.
  auto m = read_metrics(native);
  auto p = read_metrics(python);
  REQUIRE(m.size() > 5);
  for (const auto& [key, value] : m) {
    INFO(key);
    REQUIRE(p.count(key) == 1);
    CHECK(p.at(key) == value);
  }
  CHECK(p.at("python_polls") == 6 * (74000 / 60 + 1));
  CHECK(p.at("python_fallthroughs") == 0);
  const std::string log = read_file(python / "agents" / "tc_5.jsonl");
  const auto record = nlohmann::json::parse(log.substr(0, log.find('\n')));
  CHECK(record["detail"]["fallback"] == false);
  CHECK(record["detail"]["rationale"].is_string());
}

TEST_CASE("a Python agent asking the emulated backend through host.call_llm replays byte for byte") {
  TempDir tmp("python-llm");
  const auto run = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=2h", scenario("case_iib").string(),
                               examples("llm_python.yaml").string(), run.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto m = read_metrics(run);
  CHECK(m.at("llm_calls") == 6 * 120);
  CHECK(m.at("python_llm_calls") == 6 * 120);
  CHECK(m.at("python_fallthroughs") == 0);
  CHECK(lines_of(read_file(run / "llm" / "calls.jsonl")) == 6 * 120);
  r = run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));
  CHECK(run_outputs(run, true) == run_outputs(tmp.path() / "again", true));
  // The answers were the stand-in's: its rationale is in the agents' logs.
  CHECK_THAT(read_file(run / "agents" / "cc_1000.jsonl"), Catch::Contains("\"rationale\":\""));
}

TEST_CASE("hostile Python agents fall through with their reasons and the run completes") {
  TempDir tmp("python-hostile");
  const auto run = tmp.path() / "run";
  const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=1h", scenario("case_iib").string(),
                                     test_agents("hostile_mas.yaml").string(), run.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto m = read_metrics(run);
  const double polls = 60;  // t = 0, 60, ..., 3540 s
  CHECK(m.at("python_polls") == 6 * polls);
  CHECK(m.at("python_fallthroughs") == 5 * polls);
  CHECK(m.at("python_fallthroughs_exception") == polls);
  CHECK(m.at("python_fallthroughs_not_finite") == polls);
  CHECK(m.at("python_fallthroughs_not_a_mapping") == polls);
  CHECK(m.at("python_fallthroughs_import") == polls);
  CHECK(m.at("python_fallthroughs_missing_key") == polls);
  const auto first = [&](const std::string& agent) {
    const std::string text = read_file(run / "agents" / (agent + ".jsonl"));
    return nlohmann::json::parse(text.substr(0, text.find('\n'))).at("detail");
  };
  CHECK(first("tc_5")["error"] == "ValueError: no answer today");
  CHECK(first("cc_1000")["fallback_reason"] == "not_finite");
  CHECK(first("tc_20")["fallback_reason"] == "not_a_mapping");
  CHECK_THAT(first("tc_0")["error"].get<std::string>(), Catch::Contains("arcmas_missing_dependency"));
  CHECK(first("cc_3000")["fallback_reason"] == "missing_key");
  CHECK(first("tc_heater")["fallback"] == false);
  // Falling through is proposing the rule value: the trajectory is Rule-MAS's.
  const auto native = tmp.path() / "rule_mas";
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set duration=1h", scenario("case_iib").string(),
                              scenario("rule_mas").string(), native.string()))
              .exit_code == 0);
  CHECK(read_file(run / "trajectory.csv") == read_file(native / "trajectory.csv"));
}

TEST_CASE("a Python agent slower than its max_wall_s fails the run with the line of that key") {
  TempDir tmp("python-slow");
  const auto run = tmp.path() / "run";
  const auto arch = test_agents("slow_mas.yaml");
  const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=10min", scenario("case_iib").string(),
                                     arch.string(), run.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains(arch.string() + ":9:15: agents[0].params.max_wall_s: agent 'tc_heater': propose() took"));
  CHECK_THAT(r.output, Catch::Contains("more than max_wall_s 0.05 s"));
  const auto manifest = nlohmann::json::parse(read_file(run / "manifest.json"));
  CHECK(manifest["status"] == "failed");
  CHECK_FALSE(std::filesystem::exists(run / "metrics.json"));
}

TEST_CASE("a Python agent's module that is not there is a located error before the first sample") {
  TempDir tmp("python-missing");
  const auto arch = tmp.path() / "arch.yaml";
  std::string text = read_file(test_agents("slow_mas.yaml"));
  text.replace(text.find("module: hostile"), 15, "module: nowhere");
  write_file(arch, text);
  const auto r = run_cli(fmt::format("run {} {} --out {} -q", scenario("case_iib").string(), arch.string(),
                                     (tmp.path() / "run").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(arch.string() + ":7:15: agents[0].params.module: no Python module 'nowhere' in " + tmp.path().string() + " or on Python's path"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "run" / "trajectory.csv"));
}

TEST_CASE("Python agents polled concurrently (their LLM calls overlapping) give the same run") {
  TempDir tmp("python-concurrent");
  // llm_python.yaml with every agent concurrent, its module found by an absolute path.
  std::string text = read_file(examples("llm_python.yaml"));
  const std::string from = "class: AskingAgent, ";
  const std::string to = from + "concurrent: true, path: " + examples("").string() + ", ";
  std::size_t n = 0;
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()), ++n)
    text.replace(at, from.size(), to);
  REQUIRE(n == 6);
  write_file(tmp.path() / "concurrent.yaml", text);
  const auto one = tmp.path() / "one", all = tmp.path() / "all";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=2h", scenario("case_iib").string(),
                               examples("llm_python.yaml").string(), one.string()));
  REQUIRE(r.exit_code == 0);
  r = run_cli(fmt::format("run {} {} --out {} -q --set duration=2h", scenario("case_iib").string(),
                          (tmp.path() / "concurrent.yaml").string(), all.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(read_metrics(all).at("python_llm_calls") == 6 * 120);
  CHECK(run_outputs_without_latencies(one) == run_outputs_without_latencies(all));
}
