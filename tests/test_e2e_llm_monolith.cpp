// End-to-end: Architecture D (the llm_monolith controller) through the real
// CLI, on scenarios/cowbarn/monolith_d.yaml as it is. `emulated` is the
// offline stand-in backend; LlmTestServer is a loopback stand-in for an
// OpenAI-compatible server (no model behind it), used for the failure paths.
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "support/llm_test_server.hpp"
#include "support/test_support.hpp"

using namespace arcmas::test;
using nlohmann::json;

namespace {

std::vector<json> jsonl(const std::filesystem::path& p) {
  std::vector<json> out;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

std::filesystem::path run_ok(const std::filesystem::path& out, const std::string& scenario_name,
                             const std::string& extra = "") {
  const auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario(scenario_name).string(),
                                     scenario("monolith_d").string(), out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  FAIL("no column " << name);
  return 0;
}

}  // namespace

TEST_CASE("D on Case IIB: one call a minute, every call logged, the command moved at most 10 %/min") {
  TempDir tmp("e2e-mono-iib");
  const auto out = run_ok(tmp.path() / "d", "case_iib");
  const auto m = read_metrics(out);
  // 74 000 s at one call every 60 s from t = 0: 1 234 calls, all answered.
  CHECK(m.at("controller_calls") == 1234);
  CHECK(m.at("llm_calls") == 1234);
  CHECK(m.at("fallthroughs") == 0);
  CHECK(m.at("schema_failures") == 0);
  CHECK(m.at("samples_rate_limited") > 0);
  const auto calls = jsonl(out / "controller.jsonl");
  REQUIRE(calls.size() == 1234);
  for (std::size_t k = 0; k < calls.size(); ++k) {
    const json& c = calls[k];
    CHECK(c.at("t") == 60.0 * static_cast<double>(k));
    const std::string state = c.at("detail").at("state");
    // Never a disturbance: no outdoor temperature, no cow count.
    CHECK(state.find("T_out") == std::string::npos);
    CHECK(state.find("n_cows") == std::string::npos);
    CHECK(c.at("detail").at("rationale").get<std::string>().rfind("[emulated] ", 0) == 0);
    // The answer is whole percent; the command is that percent of 0..100.
    for (const char* mv : {"u1", "u2"}) {
      const double p = c.at("detail").at("percent").at(mv);
      CHECK(p == std::floor(p));
      CHECK(c.at("detail").at("command").at(mv) == p);
    }
  }
  // The history holds the last three calls, and the previous command is the
  // command held: at the 5th call, the 2nd to 4th calls' commands.
  const std::string fifth = calls[4].at("detail").at("state");
  CHECK(fifth.find("t = 0 s:") == std::string::npos);
  for (int k = 1; k <= 3; ++k) CHECK(fifth.find(fmt::format("t = {} s:", 60 * k)) != std::string::npos);
  CHECK(fifth.find(fmt::format("Your previous command: u1 = {:.1f} %",
                               calls[3].at("detail").at("command").at("u1").get<double>())) != std::string::npos);

  // The host's move limit: 10 %/min is 1/3 % per 2 s sample, on both MVs.
  const auto rows = read_csv(out / "trajectory.csv");
  const std::size_t u1 = column(rows[0], "u1"), u2 = column(rows[0], "u2");
  double largest = 0;
  for (std::size_t r = 2; r < rows.size(); ++r)
    for (std::size_t c : {u1, u2})
      largest = std::max(largest, std::abs(std::stod(rows[r][c]) - std::stod(rows[r - 1][c])));
  CHECK(largest <= 10.0 * 2 / 60 + 1e-9);
  CHECK(largest > 0.3);

  // The static part of the prompt is the same bytes at every call (cacheable).
  const auto cassette = jsonl(out / "llm" / "calls.jsonl");
  std::string system;
  std::size_t requests = 0;
  for (const auto& line : cassette) {
    if (!line.contains("request")) continue;
    const std::string s = line.at("request").at("messages").at(0).at("content");
    if (system.empty()) system = s;
    CHECK(s == system);
    ++requests;
  }
  CHECK(requests == 1234);
  CHECK(system.find("1. sick [safety]: C <= a bound given at each step (sp_cc_3000); helps: raise u1 (fan)") !=
        std::string::npos);
  CHECK(system.find("4. warm [comfort]: T >= a bound given at each step (sp_tc_5); helps: lower u1 (fan), raise u2 (heater)") !=
        std::string::npos);
  CHECK(system.find("- u1 (fan): from 0 to 100 %; answer a whole percent of that range. More fan") != std::string::npos);

  // Same inputs, same bytes.
  const auto again = run_ok(tmp.path() / "d2", "case_iib");
  for (const char* f : {"trajectory.csv", "controller.jsonl", "metrics.json", "orchestrator.jsonl"})
    CHECK(read_file(out / f) == read_file(again / f));
}

TEST_CASE("D on mixed_4day: scheduled bounds and defaults are rendered at each call") {
  TempDir tmp("e2e-mono-4day");
  const auto out = run_ok(tmp.path() / "d", "mixed_4day", "--set duration=20h");
  const auto calls = jsonl(out / "controller.jsonl");
  REQUIRE(calls.size() == 1200);  // D calls every 60 s here too
  auto state_at = [&](double t) {
    for (const auto& c : calls)
      if (c.at("t") == t) return c.at("detail").at("state").get<std::string>();
    FAIL("no call at " << t);
    return std::string();
  };
  // u0 is 50 % until 3 h, then 40 % until 8 h; sp_cc_1000 is 1200 ppm from 16 h to 19 h.
  CHECK(state_at(2 * 3600.0).find("u1 (fan) default now 50.0 %") != std::string::npos);
  CHECK(state_at(4 * 3600.0).find("u1 (fan) default now 40.0 %") != std::string::npos);
  CHECK(state_at(15 * 3600.0).find("3. air: C <= 1000.0 ppm") != std::string::npos);
  CHECK(state_at(17 * 3600.0).find("3. air: C <= 1200.0 ppm") != std::string::npos);
}

TEST_CASE("D against a loopback server: malformed, schema-violating and late answers hold the command") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::valid(R"({"u1": 30, "u2": 20, "rationale": "test stand-in"})"));
  server.push(LlmBehaviour::valid(R"({"u1": 70, "u2": 10, "rationale": "test stand-in"})"));                                // t = 0
  server.push(LlmBehaviour::malformed(R"({"u1": 4)"));                                                                      // t = 60
  server.push(LlmBehaviour::schema_violation(R"({"u1": "high", "u2": 10, "rationale": "x"})"));                             // t = 120
  server.push(LlmBehaviour::valid(R"({"u1": 70, "u2": 10, "rationale": "late"})").after(std::chrono::milliseconds(1500)));  // t = 180
  server.push(LlmBehaviour::valid(R"({"u1": 170, "u2": 10, "rationale": "x"})"));                                           // t = 240
  server.push(LlmBehaviour::http_500());                                                                                    // t = 300
  TempDir tmp("e2e-mono-faults");
  const auto out = run_ok(
      tmp.path() / "d", "case_iib",
      fmt::format("--set duration=420 --set llm_deadline=0.5 "
                  "--set 'llm_backends.monolith={{plugin: openai_compat, base_url: \"{}\", model: m, retries: 0}}'",
                  server.base_url()));
  const auto calls = jsonl(out / "controller.jsonl");
  REQUIRE(calls.size() == 7);
  CHECK(calls[0].at("detail").at("command") == json{{"u1", 70.0}, {"u2", 10.0}});
  const std::vector<std::string> reasons = {"malformed_json", "schema", "timeout", "out_of_range", "http_status"};
  for (std::size_t k = 1; k <= 5; ++k) {
    INFO("call " << k);
    CHECK(calls[k].at("detail").at("fallback_reason") == reasons[k - 1]);
    CHECK(calls[k].at("detail").at("held") == json{{"u1", 70.0}, {"u2", 10.0}});
  }
  CHECK(calls[6].at("detail").at("command") == json{{"u1", 30.0}, {"u2", 20.0}});
  const auto m = read_metrics(out);
  CHECK(m.at("fallthroughs") == 5);
  CHECK(m.at("schema_failures") == 3);  // malformed, ill-typed, out of range: answers that came but were not valid
  CHECK(m.at("fallthroughs_timeout") == 1);
  CHECK(m.at("fallthroughs_http_status") == 1);
  // The held command is what the actuators get: u1 climbs from 50 % to 70 %
  // at 1/3 % per sample (reached at t = 118 s), u2 to 10 %, and both stay
  // there through the five failures until the answer at t = 360 s.
  const auto rows = read_csv(out / "trajectory.csv");
  const std::size_t u1 = column(rows[0], "u1"), u2 = column(rows[0], "u2");
  std::size_t checked = 0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const double t = std::stod(rows[r][0]);
    if (t < 118 || t >= 360) continue;
    CHECK(std::stod(rows[r][u1]) == Approx(70.0).margin(1e-9));
    CHECK(std::stod(rows[r][u2]) == Approx(10.0).margin(1e-9));
    ++checked;
  }
  CHECK(checked == 121);
  const std::size_t after = 1 + 360 / 2 + 1;  // t = 362 s: moving towards 30 %
  CHECK(std::stod(rows[after][u1]) == Approx(70.0 - 2.0 / 3).margin(1e-9));
}

TEST_CASE("D: bad conditioning and bad monolith parameters are located, nothing runs") {
  TempDir tmp("e2e-mono-bad");
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set controller.conditioning.u9.rate_limit=3",
                               scenario("case_iib").string(), scenario("monolith_d").string(),
                               (tmp.path() / "a").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("controller.conditioning.u9: unknown MV 'u9'"));
  r = run_cli(fmt::format("run {} {} --out {} -q --set controller.params.constraints.0.cv=T_out",
                          scenario("case_iib").string(), scenario("monolith_d").string(), (tmp.path() / "b").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("controller.params.constraints[0].cv: 'T_out' is not a measured CV"));
  r = run_cli(fmt::format("run {} {} --out {} -q --set controller.conditioning.u1.clip=[5,1]",
                          scenario("case_iib").string(), scenario("monolith_d").string(), (tmp.path() / "c").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("controller.conditioning.u1.clip: lo (5) must not exceed hi (1)"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "a"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "b"));
}
