// End-to-end: Architecture B (llm operators under the rule-based chain) and
// Rule-MAS through the real CLI. The `emulated` backend is an offline
// stand-in for a local model; LlmTestServer is a loopback stand-in for an
// OpenAI-compatible or Anthropic server (no model behind either).
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arcmas/toolkit/request_hash.hpp"
#include "llm_answers.hpp"
#include "llm_test_server.hpp"
#include "base/sha256.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
using nlohmann::json;

namespace {

std::filesystem::path run_ok(const std::filesystem::path& out, const std::string& scenario_name,
                             const std::string& arch, const std::string& extra = "") {
  auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario(scenario_name).string(), scenario(arch).string(),
                               out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

std::vector<json> jsonl(const std::filesystem::path& p) {
  std::vector<json> out;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

// The fall-through reasons, each counted as fallthroughs_<reason>.
const std::vector<std::string> kReasons = {"transport", "timeout", "http_status", "malformed_json",
                                           "schema", "out_of_range", "too_large"};

/** The per-reason counters of @p m, every reason present. */
std::map<std::string, double> by_reason(const std::map<std::string, double>& m) {
  std::map<std::string, double> out;
  for (const auto& r : kReasons) out[r] = m.at("fallthroughs_" + r);
  return out;
}

// The backend as a --set: the whole llm_backends.operator entry.
std::string backend(const std::string& flow_map) { return "--set 'llm_backends.operator=" + flow_map + "'"; }

}  // namespace

TEST_CASE("B on Case IIB with the emulated stand-in: eight-seed medians in the paper's bands", "[slow]") {
  TempDir tmp("e2e-b-seeds");
  const auto runs = run_seeds(tmp.path(), "case_iib", "llm_mas_b", 8);
  for (const auto& m : runs) {
    CHECK(m.at("fallthroughs") == 0);
    for (const auto& [reason, n] : by_reason(m)) CHECK(n == 0);
    CHECK(m.at("llm_polls") == 6 * 1234);
    CHECK(m.at("llm_calls") == 6 * 1234);
  }
  WARN("B (llm_mas_b, emulated backend) on Case IIB:\n"
       << case_iib_table(runs));
  // The paper's B row: T_min -8.3 degC, T<0 3.38 h, C>1000 7.52 h,
  // C>3000 0.00 h, heater 435 kWh.
  CHECK(std::fabs(median(runs, "T_min") - -8.3) <= 1.0);
  CHECK(std::fabs(median(runs, "hours_T_below_0") - 3.38) <= 0.15 * 3.38);
  CHECK(std::fabs(median(runs, "hours_C_above_1000") - 7.52) <= 0.15 * 7.52);
  CHECK(median(runs, "hours_C_above_3000") < 0.01);
  CHECK(std::fabs(median(runs, "heater_kWh") - 435) <= 0.05 * 435);
}

TEST_CASE("Rule-MAS shows the paper's ordering against A") {
  TempDir tmp("e2e-rule-mas");
  auto m = [&](const char* s, const char* a) { return read_metrics(run_ok(tmp.path() / (std::string(s) + a), s, a)); };
  const auto iib_a = m("case_iib", "arc"), iib_r = m("case_iib", "rule_mas");
  CHECK(iib_r.at("hours_T_below_0") > iib_a.at("hours_T_below_0"));
  const auto harsh_a = m("harsh_day", "arc"), harsh_r = m("harsh_day", "rule_mas");
  CHECK(harsh_r.at("hours_T_below_0") > harsh_a.at("hours_T_below_0"));
  const auto mixed_a = m("mixed_4day", "arc"), mixed_r = m("mixed_4day", "rule_mas");
  CHECK(mixed_r.at("heater_kWh") > mixed_a.at("heater_kWh"));
  CHECK(mixed_r.at("hours_T_below_3p5") > mixed_a.at("hours_T_below_3p5"));
  // The chatter of the rule-based reformulation (the paper: 132 flips against 22).
  CHECK(mixed_r.at("mode_flips") > mixed_a.at("mode_flips"));
  CHECK(mixed_r.count("fallthroughs") == 0);  // no LLM, no LLM counters
}

TEST_CASE("openai_compat against the loopback stand-in: every injected failure falls through under its reason") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  // 22 failures, answered to the first requests of the run; with retries
  // off, each costs its poll exactly one fall-through.
  server.push(4, LlmBehaviour::malformed());
  server.push(3, LlmBehaviour::schema_violation());
  server.push(3, LlmBehaviour::http_500());
  server.push(3, LlmBehaviour::sleep(std::chrono::milliseconds(1500)));
  server.push(2, LlmBehaviour::hang_up());
  // What llama.cpp's server wrote for a number whose bounds its grammar
  // dropped, and an integer past the bound.
  server.push(2, LlmBehaviour::valid(R"({"mode":"ACTIVE","intensity":123E1231231231231231,"rationale":"x"})"));
  server.push(1, LlmBehaviour::valid(R"({"mode":"ACTIVE","intensity":150,"rationale":"x"})"));
  server.push(4, LlmBehaviour::valid(R"({"mode":"ACTIVE","intensity":50,"rationale":")" + std::string(40000, 'x') + "\"}"));
  TempDir tmp("e2e-openai");
  const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
                          "--set duration=1h " +
                              backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: test-stand-in, "
                                                  "retries: 0, read_timeout_s: 0.5, max_response_bytes: 32768}}",
                                                  server.base_url())));
  auto m = read_metrics(out);
  CHECK(m.at("fallthroughs") == 22);
  const std::map<std::string, double> expected = {{"transport", 2}, {"timeout", 3}, {"http_status", 3}, {"malformed_json", 4}, {"schema", 3}, {"out_of_range", 3}, {"too_large", 4}};
  CHECK(by_reason(m) == expected);
  // The agents' logs name the same reasons, as many times.
  std::map<std::string, double> logged;
  for (const char* agent : {"tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"})
    for (const auto& rec : jsonl(out / "agents" / (std::string(agent) + ".jsonl")))
      if (rec.at("detail").at("fallback") == true) logged[rec.at("detail").at("fallback_reason")] += 1;
  CHECK(logged == expected);
  CHECK(m.at("llm_polls") == 6 * 60);
  CHECK(m.at("llm_calls") == 6 * 60);
  CHECK(server.request_count() == 6 * 60);
  // The request carries the schema as a structured-output format.
  const json sent = server.last_request().json();
  CHECK(sent.at("response_format").at("type") == "json_schema");
  CHECK(sent.at("model") == "test-stand-in");

  // Every proposal in [0, 100] and, after the first (which nothing came
  // before, so it is not slewed), within the slew limit (10 %/min over 60 s)
  // of the agent's own previous proposal.
  std::size_t falls = 0;
  for (const char* agent : {"tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"}) {
    double prev = std::nan("");
    for (const auto& rec : jsonl(out / "agents" / (std::string(agent) + ".jsonl"))) {
      const double u = rec.at("u").get<double>();
      CHECK(u >= 0.0);
      CHECK(u <= 100.0);
      if (!std::isnan(prev)) CHECK(std::fabs(u - prev) <= 10.0 + 1e-9);
      falls += rec.at("detail").at("fallback").get<bool>();
      prev = u;
    }
  }
  CHECK(falls == 22);
}

TEST_CASE("anthropic against the loopback stand-in: tool output, cache_control, fall-throughs") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  server.push(2, LlmBehaviour::malformed());
  server.push(2, LlmBehaviour::schema_violation());
  server.push(2, LlmBehaviour::http_500());
  TempDir tmp("e2e-anthropic");
  ::setenv("ARCMAS_TEST_ANTHROPIC_KEY", "test-key-not-secret", 1);
  const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
                          "--set duration=30min " +
                              backend(fmt::format("{{plugin: anthropic, base_url: '{}', model: test-stand-in, "
                                                  "retries: 0, api_key_env: ARCMAS_TEST_ANTHROPIC_KEY}}",
                                                  server.base_url())));
  auto m = read_metrics(out);
  CHECK(m.at("fallthroughs") == 6);
  CHECK(m.at("llm_polls") == 6 * 30);
  const auto last = server.last_request();
  CHECK(last.header("x-api-key") == "test-key-not-secret");
  const json sent = last.json();
  CHECK(sent.at("tool_choice").at("type") == "tool");
  CHECK(sent.at("system").at(0).at("cache_control").at("type") == "ephemeral");
}

TEST_CASE("one poll of six agents takes about one latency, not six") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  const auto latency = std::chrono::milliseconds(400);
  server.set_latency(latency);
  TempDir tmp("e2e-concurrency");
  // Four polls (t = 0, 60, 120, 180 s) of six agents each.
  const auto t0 = std::chrono::steady_clock::now();
  run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
         "--set duration=240 " +
             backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: m}}", server.base_url())));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per_poll = wall / 4.0, L = std::chrono::duration<double>(latency).count();
  WARN(fmt::format("4 polls of 6 agents at {:.0f} ms latency: {:.3f} s per poll = {:.2f} x L (sequential would be 6 x L)",
                   L * 1000, per_poll, per_poll / L));
  CHECK(server.request_count() == 24);
  CHECK(per_poll < 3 * L);
}

TEST_CASE("the poll deadline turns late answers into fall-throughs") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  // Answers take 3 s; the poll's deadline is 0.3 s. Without the deadline
  // the two polls alone would take 6 s; with it the whole run, start-up
  // included, takes well under that, however loaded the machine is.
  constexpr double kLatency = 3.0;
  server.set_latency(std::chrono::milliseconds(static_cast<int>(kLatency * 1000)));
  TempDir tmp("e2e-deadline");
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
                          "--set duration=120 --set llm_deadline=0.3 " +
                              backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: m, retries: 0, "
                                                  "read_timeout_s: 10}}",
                                                  server.base_url())));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(read_metrics(out).at("fallthroughs") == 12);
  CHECK(read_metrics(out).at("fallthroughs_timeout") == 12);
  CHECK(wall < 2 * kLatency);  // two polls, each cut at the 0.3 s deadline
  for (const auto& rec : jsonl(out / "agents" / "tc_0.jsonl")) CHECK(rec.at("detail").at("fallback_reason") == "timeout");
}

TEST_CASE("a run recorded against the stand-in replays byte for byte") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  server.push(2, LlmBehaviour::malformed());
  server.push(1, LlmBehaviour::http_500());
  TempDir tmp("e2e-replay");
  const auto live = run_ok(tmp.path() / "live", "case_iib", "llm_mas_b",
                           "--set duration=1h " +
                               backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: m, retries: 0}}",
                                                   server.base_url())));
  const auto cassette = live / "llm" / "calls.jsonl";
  REQUIRE(std::filesystem::exists(cassette));
  const std::size_t served = server.request_count();
  const auto replayed =
      run_ok(tmp.path() / "replayed", "case_iib", "llm_mas_b",
             "--set duration=1h " + backend(fmt::format("{{plugin: replay, cassette: '{}'}}", cassette.string())));
  CHECK(server.request_count() == served);  // nothing asked of the server
  CHECK(read_file(live / "trajectory.csv") == read_file(replayed / "trajectory.csv"));
  CHECK(read_file(live / "agents" / "tc_5.jsonl") == read_file(replayed / "agents" / "tc_5.jsonl"));
  CHECK(read_metrics(live).at("fallthroughs") == 3);
  CHECK(read_metrics(replayed).at("fallthroughs") == 3);
  CHECK(by_reason(read_metrics(replayed)) == by_reason(read_metrics(live)));
  CHECK(read_metrics(replayed).at("fallthroughs_malformed_json") == 2);
  CHECK(read_metrics(replayed).at("fallthroughs_http_status") == 1);
  // The HTTP backend reports the exchange's wall time; the replay logs the
  // same number (the agents' logs above are byte-identical).
  double latency = 0;
  for (const auto& rec : jsonl(live / "agents" / "tc_5.jsonl")) latency += rec.at("detail").at("latency_s").get<double>();
  CHECK(latency > 0.0);

  // A different run asks for answers the cassette does not have: it stops,
  // naming the request.
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=1h --seed 99 {}", scenario("case_iib").string(),
                               scenario("llm_mas_b").string(), (tmp.path() / "miss").string(),
                               backend(fmt::format("{{plugin: replay, cassette: '{}'}}", cassette.string()))));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("replay: no recorded answer for request"));
  auto manifest = json::parse(read_file(tmp.path() / "miss" / "manifest.json"));
  CHECK(manifest.at("status") == "failed");
}

TEST_CASE("an over-size answer falls through as too_large, is recorded cut, and replays the same") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  // Two answers of 200 kB against a cap of 16 kB.
  server.push(2, LlmBehaviour::valid(std::string(200000, 'x')));
  TempDir tmp("e2e-too-large");
  const auto live = run_ok(tmp.path() / "live", "case_iib", "llm_mas_b",
                           "--set duration=30min " +
                               backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: m, retries: 2, "
                                                   "max_response_bytes: 16384}}",
                                                   server.base_url())));
  auto m = read_metrics(live);
  CHECK(m.at("fallthroughs") == 2);
  CHECK(m.at("fallthroughs_too_large") == 2);
  CHECK(server.request_count() == 6 * 30);  // not retried

  std::size_t cut = 0;
  for (const auto& line : jsonl(live / "llm" / "calls.jsonl")) {
    if (!line.contains("reason")) continue;
    ++cut;
    CHECK(line.at("reason") == "too_large");
    CHECK(line.at("status") == "error");
    CHECK(line.at("error").get<std::string>().rfind("too_large", 0) == 0);
    const auto response = line.at("response").get<std::string>();
    CHECK(response.size() == 4096);  // the first 4 KB of what was read
    CHECK(response.rfind("{\"", 0) == 0);
  }
  CHECK(cut == 2);
  std::size_t reasons = 0;
  for (const char* agent : {"tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"})
    for (const auto& rec : jsonl(live / "agents" / (std::string(agent) + ".jsonl")))
      reasons += rec.at("detail").value("fallback_reason", json()) == "too_large";
  CHECK(reasons == 2);

  const std::size_t served = server.request_count();
  const auto replayed = run_ok(tmp.path() / "replayed", "case_iib", "llm_mas_b",
                               "--set duration=30min " +
                                   backend(fmt::format("{{plugin: replay, cassette: '{}'}}",
                                                       (live / "llm" / "calls.jsonl").string())));
  CHECK(server.request_count() == served);
  CHECK(read_file(live / "trajectory.csv") == read_file(replayed / "trajectory.csv"));
  for (const char* agent : {"tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"})
    CHECK(read_file(live / "agents" / (std::string(agent) + ".jsonl")) ==
          read_file(replayed / "agents" / (std::string(agent) + ".jsonl")));
  CHECK(read_metrics(replayed).at("fallthroughs_too_large") == 2);
  CHECK(read_metrics(replayed).at("fallthroughs") == 2);
}

TEST_CASE("the chain's priority holds whatever the backend says", "[slow]") {
  TempDir tmp("e2e-adversary");
  // The chain without the move suppression, so that every sample's u1 is the
  // selectors' output itself.
  const std::string chain =
      "--set 'orchestrator.params.mvs.u1=[{init: u0}, {min: [tc_5]}, {max: [cc_1000, tc_20]}, {min: [tc_0]}, "
      "{max: [cc_3000]}, {clip: [0, 100]}]'";
  const auto run = [&](const std::string& name, const std::string& faults, const std::string& guard) {
    std::string sets = chain + " " + backend("{plugin: emulated, " + faults + "}");
    if (!guard.empty())
      for (int i : {3, 4}) sets += fmt::format(" --set agents.{}.params.guard={}", i, guard);
    return run_ok(tmp.path() / name, "case_iib", "llm_mas_b", sets);
  };
  for (const std::string faults : {"fault_wrong_mode: 1.0", "fault_malformed: 1.0"}) {
    INFO(faults);
    const auto dir = run(faults.substr(6, 5), faults, "");
    // The held proposals of the two overrides at every sample.
    auto held = [&](const char* agent) {
      std::vector<std::pair<double, double>> polls;
      for (const auto& rec : jsonl(dir / "agents" / (std::string(agent) + ".jsonl")))
        polls.emplace_back(rec.at("t").get<double>(), rec.at("u").get<double>());
      return polls;
    };
    const auto tc0 = held("tc_0"), cc3000 = held("cc_3000");
    auto rows = read_csv(dir / "trajectory.csv");
    const auto& h = rows[0];
    auto col = [&](const char* c) { return static_cast<std::size_t>(std::find(h.begin(), h.end(), c) - h.begin()); };
    std::size_t binding = 0, kept = 0, won = 0, k = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const double t = std::stod(rows[i][col("t")]);
      while (k + 1 < tc0.size() && tc0[k + 1].first <= t) ++k;
      const double T = std::stod(rows[i][col("T_meas")]), C = std::stod(rows[i][col("C_meas")]);
      const double u1 = std::stod(rows[i][col("u1")]);
      const std::string& w = rows[i][col("u1_winner")];
      // Structure, whatever the answers: never below the sick-cow request,
      // never above the freeze request unless the sick-cow one lifts it.
      CHECK(u1 >= std::min(100.0, cc3000[k].second) - 1e-9);
      if (w != "cc_3000") CHECK(u1 <= std::max(0.0, tc0[k].second) + 1e-9);
      if (C > 3150 || T < -0.5) {
        ++binding;
        // Held: the sick-cow request is met; the freeze request is met unless
        // the sick-cow override outranks it.
        const bool ok = C > 3150 ? u1 >= cc3000[k].second - 1e-9
                                 : (u1 <= tc0[k].second + 1e-9 || w == "cc_3000");
        kept += ok;
        won += w == "cc_3000" || w == "tc_0";
      }
    }
    INFO(binding << " binding samples, " << won << " won by an override");
    CHECK(binding > 100);
    CHECK(kept == binding);
    CHECK(won > binding / 2);
    if (faults == "fault_wrong_mode: 1.0")
      CHECK(read_metrics(dir).at("guard_overrides") > 0);
    else
      CHECK(read_metrics(dir).at("fallthroughs") == 6 * 1234);
  }
  // Without the guard, wrong answers from the overrides cost freeze or
  // sick-cow hours.
  const auto on = read_metrics(tmp.path() / "wrong");
  const auto off = read_metrics(run("wrong-unguarded", "fault_wrong_mode: 1.0", "false"));
  WARN("wrong-mode backend: guard on: T<0 " << on.at("hours_T_below_0") << " h, C>3000 "
                                            << on.at("hours_C_above_3000") << " h; guard off: "
                                            << off.at("hours_T_below_0") << " h, " << off.at("hours_C_above_3000")
                                            << " h");
  CHECK(off.at("hours_T_below_0") + off.at("hours_C_above_3000") >
        on.at("hours_T_below_0") + on.at("hours_C_above_3000"));
}

TEST_CASE("LLM configuration problems are caught at start-up and run-time ones fall through") {
  TempDir tmp("e2e-llm-bad");
  SECTION("a missing API key variable") {
    ::unsetenv("ARCMAS_TEST_MISSING_KEY");
    auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(),
                                 scenario("llm_mas_b").string(), (tmp.path() / "run").string(),
                                 backend("{plugin: openai_compat, model: m, api_key_env: ARCMAS_TEST_MISSING_KEY}")));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("ARCMAS_TEST_MISSING_KEY"));
    CHECK_THAT(r.output, Catch::Contains("llm_backends.operator"));
    CHECK_FALSE(std::filesystem::exists(tmp.path() / "run"));
  }
  SECTION("an unknown key for the named backend plugin") {
    auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(),
                                 scenario("llm_mas_b").string(), (tmp.path() / "run").string(),
                                 backend("{plugin: openai_compat, model: m, fault_malformed: 0.1}")));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("unknown key 'fault_malformed'"));
  }
  SECTION("an output schema file that does not parse") {
    write_file(tmp.path() / "broken.schema.json", "{\"type\": \"object\", ");
    auto r = run_cli(fmt::format("run {} {} --out {} -q --set agents.0.params.output_schema={}",
                                 scenario("case_iib").string(), scenario("llm_mas_b").string(),
                                 (tmp.path() / "run").string(), (tmp.path() / "broken.schema.json").string()));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("agents[0].params.output_schema"));
    CHECK_THAT(r.output, Catch::Contains("does not parse"));
  }
  SECTION("an unreachable server: every poll falls through, the run completes") {
    RefusedPort closed;
    const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
                            "--set duration=10min " +
                                backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: m, retries: 1, "
                                                    "backoff_s: 0.01}}",
                                                    closed.base_url())));
    auto m = read_metrics(out);
    CHECK(m.at("fallthroughs") == 6 * 10);
    CHECK(m.at("fallthroughs_transport") == 6 * 10);
    CHECK(m.at("llm_calls") == 2 * 6 * 10);  // one retry each
    const auto recs = jsonl(out / "agents" / "tc_5.jsonl");
    REQUIRE(recs.size() == 10);
    CHECK(recs[0].at("detail").at("fallback") == true);
    CHECK_THAT(recs[0].at("detail").dump(), Catch::Contains("fallback_reason"));
  }
  SECTION("a wrong model name: the server's refusal is the logged reason") {
    LlmTestServer server;
    server.set_default(LlmBehaviour::not_found("model 'qwen-typo' not found (test stand-in)"));
    const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
                            "--set duration=5min " +
                                backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: qwen-typo}}",
                                                    server.base_url())));
    CHECK(read_metrics(out).at("fallthroughs") == 6 * 5);
    CHECK(read_metrics(out).at("fallthroughs_http_status") == 6 * 5);
    CHECK_THAT(read_file(out / "agents" / "cc_1000.jsonl"), Catch::Contains("qwen-typo"));
  }
}

TEST_CASE("a state template of one's own changes the prompt, not what the emulated stand-in answers") {
  TempDir tmp("e2e-own-template");
  // Other words, other order, other precision, and no "recommended mode"
  // line for a text reader to find.
  const auto mine = tmp.path() / "terse_state.txt";
  write_file(mine,
             "t={{t}}s {{cv}}={{y:.1f}}{{unit}} (sp {{sp}}), off by {{v:+.1f}}.\n"
             "{{#oscillating}}\n"
             "It keeps switching; settle it.\n"
             "{{/oscillating}}\n"
             "Suggested: {{recommended_mode}} / {{alpha:.2f}}. Answer in JSON.\n");
  const auto shipped = run_ok(tmp.path() / "shipped", "case_iib", "llm_mas_b", "--set duration=4h");
  const auto own = run_ok(tmp.path() / "own", "case_iib", "llm_mas_b",
                          "--set duration=4h --set prompts.operator_state=" + mine.string());
  // The same run...
  CHECK(read_file(shipped / "trajectory.csv") == read_file(own / "trajectory.csv"));
  CHECK(read_file(shipped / "metrics.json") == read_file(own / "metrics.json"));
  CHECK(read_file(shipped / "orchestrator.jsonl") == read_file(own / "orchestrator.jsonl"));
  for (const char* agent : {"tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"}) {
    INFO(agent);
    auto a = jsonl(shipped / "agents" / (std::string(agent) + ".jsonl"));
    auto b = jsonl(own / "agents" / (std::string(agent) + ".jsonl"));
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      // The request differs, so does its hash; nothing else may.
      CHECK(a[i]["detail"]["request_hash"] != b[i]["detail"]["request_hash"]);
      a[i]["detail"].erase("request_hash");
      b[i]["detail"].erase("request_hash");
      CHECK(a[i] == b[i]);
    }
  }
  // ...from other words: the cassette holds the new wording and the same data.
  const auto calls_a = jsonl(shipped / "llm" / "calls.jsonl"), calls_b = jsonl(own / "llm" / "calls.jsonl");
  REQUIRE(calls_a.size() == calls_b.size());
  REQUIRE(calls_b.size() == 6 * 240);
  for (std::size_t i = 0; i < calls_b.size(); ++i) {
    const auto& ra = calls_a[i].at("request");
    const auto& rb = calls_b[i].at("request");
    CHECK(ra.at("context") == rb.at("context"));
    CHECK(ra.at("messages").at(1) == rb.at("messages").at(1));
    const std::string state = rb.at("messages").at(3).at("content");
    CHECK_THAT(state, Catch::StartsWith("t=") && Catch::Contains("Suggested: "));
    CHECK(state.find("recommended mode") == std::string::npos);
    CHECK(calls_a[i].at("response") == calls_b[i].at("response"));
  }
  // The manifest names each template and its hash.
  const auto manifest = json::parse(read_file(own / "manifest.json"));
  std::map<std::string, json> prompts;
  for (const auto& p : manifest.at("prompts")) prompts[p.at("name")] = p;
  REQUIRE(prompts.size() == 3);
  CHECK(prompts.at("operator_state").at("file") == mine.string());
  CHECK(prompts.at("operator_state").at("sha256") == arcmas::sha256_hex(read_file(mine)));
  CHECK(prompts.at("operator_system").at("file") == "prompts/operator_system.txt");
}

TEST_CASE("every cassette line's request hash is the SHA-256 of its request's canonical text") {
  // The router writes the canonical text once for the hash and the line;
  // here both are worked out again from the line alone, the plain way.
  TempDir tmp("e2e-cassette-hash");
  const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b", "--set duration=10min");
  std::size_t checked = 0;
  for (const auto& line : jsonl(out / "llm" / "calls.jsonl")) {
    if (!line.contains("request")) continue;  // the format header
    const json& request = line.at("request");
    CHECK_FALSE(request.contains("timeout_s"));
    CHECK(line.at("request_hash") == arcmas::llm_request::request_hash_of(request));
    ++checked;
  }
  CHECK(checked == 6 * 10);
}

TEST_CASE("an Anthropic answer of 70 000 nested arrays is a fall-through and the run completes") {
  // 140 KB, well under max_response_bytes: refused for its depth alone.
  const std::string deep = std::string(70'000, '[') + std::string(70'000, ']');
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  server.push(2, LlmBehaviour::raw(200, R"({"type":"message","content":[{"type":"tool_use","name":"operator_output",)"
                                        R"("input":)" + deep + "}]}"));
  TempDir tmp("e2e-anthropic-deep");
  ::setenv("ARCMAS_TEST_ANTHROPIC_KEY", "test-key-not-secret", 1);
  const auto out = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b",
                          "--set duration=120 " +
                              backend(fmt::format("{{plugin: anthropic, base_url: '{}', model: test-stand-in, "
                                                  "retries: 0, api_key_env: ARCMAS_TEST_ANTHROPIC_KEY}}",
                                                  server.base_url())));
  const auto m = read_metrics(out);
  CHECK(m.at("llm_polls") == 12);
  CHECK(m.at("fallthroughs") == 2);
  CHECK(m.at("fallthroughs_malformed_json") == 2);
  CHECK(json::parse(read_file(out / "manifest.json")).at("status") == "complete");
  std::size_t refused = 0;
  for (const auto& call : jsonl(out / "llm" / "calls.jsonl"))
    refused += call.value("error", std::string()).find("nested deeper than 512 levels") != std::string::npos;
  CHECK(refused == 2);
}
