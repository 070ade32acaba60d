// The llm_monolith controller on its own: the generated answer schema, the
// prompt it renders (every CV, constraints by rank with the bound now,
// defaults now, previous command, history), its cadence, and how it holds
// its command on a failed, invalid or out-of-range answer. The host is a
// scripted stand-in that answers from a queue.
#include <catch2/catch.hpp>

#include <deque>
#include <string>
#include <vector>

#include "llm_monolith.hpp"

using arcmas::plugins::LlmMonolith;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

struct Script {
  std::deque<std::pair<int32_t, std::string>> replies;  // (status, text or error)
  std::vector<json> requests;
  std::string text, error;
};

int32_t scripted_call(void* ctx, const char*, const char* request, arcmas_llm_reply* reply) {
  auto* s = static_cast<Script*>(ctx);
  s->requests.push_back(json::parse(request));
  auto [status, body] = s->replies.empty() ? std::make_pair(ARCMAS_ERROR, std::string("transport: nothing scripted"))
                                           : s->replies.front();
  if (!s->replies.empty()) s->replies.pop_front();
  (status == ARCMAS_OK ? s->text : s->error) = body;
  reply->status = status;
  reply->text = s->text.c_str();
  reply->error = s->error.c_str();
  reply->latency_s = 0.25;
  reply->attempts = 1;
  return status;
}

// A plant with two measured CVs (a level h, a temperature q), one
// disturbance and two schedules; two MVs, one in percent, one in volts.
json context() {
  return {{"name", "llm_monolith"},
          {"signals", {"h", "q", "d_in", "h_max", "v_def"}},
          {"cvs", {"h", "q"}},
          {"period_s", 2.0},
          {"sample_period_s", 2.0},
          {"seed", 1},
          {"agents", json::array()},
          {"mvs", {"pump", "valve"}},
          // The plant's own ranges: the params narrow the pump's to 0..10 V.
          {"mv_info",
           {{"pump", {{"unit", "V"}, {"format", ".2f"}, {"min", 0.0}, {"max", 12.0}}},
            {"valve", {{"unit", "%"}, {"format", ".1f"}, {"min", 0.0}, {"max", 100.0}}}}},
          {"signal_info",
           {{"h", {{"unit", "m"}, {"format", ".3f"}}},
            {"q", {{"unit", "degC"}, {"format", ".2f"}}},
            {"d_in", {{"unit", ""}, {"format", ".4g"}}},
            {"h_max", {{"unit", ""}, {"format", ".4g"}}},
            {"v_def", {{"unit", ""}, {"format", ".4g"}}}}},
          {"initial_mv", {{"pump", 3.0}, {"valve", 50.0}}},
          {"prompts",
           {{"sys", {{"file", "sys.txt"}, {"text", "MVS\n{{actuators}}\nLIMITS\n{{constraints}}\nANSWER {{answer_example}}"}}},
            {"state",
             {{"file", "state.txt"},
              {"text",
               "t={{t}} s ({{t_h:.2f}} h)\n{{measurements}}\n{{constraints_now}}\n{{defaults}}\nprev: "
               "{{previous}}\nhist:\n{{history}}"}}}}}};
}

json params() {
  return {{"backend", "b"},
          {"llm_period", 10},
          {"history", 2},
          {"prompts", {{"system", "sys"}, {"state", "state"}}},
          {"cvs", {{"h", {{"label", "level"}, {"unit", "m"}, {"decimals", 3}}}}},
          {"mvs",
           {{"pump", {{"range", {0, 10}}, {"unit", "V"}, {"default", "v_def"}, {"label", "pump"}}},
            {"valve", {{"range", {0, 100}}, {"unit", "%"}, {"default", 50}}}}},
          {"constraints",
           {{{"name", "overflow"}, {"rank", 1}, {"cv", "h"}, {"side", "upper"}, {"bound", "h_max"}, {"band", 0.05}, {"mvs", {{"pump", "lower"}}}},
            {{"name", "cool"}, {"rank", 2}, {"cv", "q"}, {"side", "upper"}, {"bound", 40}, {"band", 1}, {"mvs", {{"valve", "raise"}}}}}}};
}

struct Harness {
  Script script;
  arcmas_host raw{sizeof(arcmas_host), &script, nullptr, nullptr, &scripted_call, nullptr};
  sdk::Host host{&raw};
  LlmMonolith make(const json& p = params()) { return LlmMonolith(sdk::Params(p), sdk::Context(context()), host); }
};

struct Step {
  double mv[2];
  int32_t winner[2];
};

Step step(LlmMonolith& c, std::int64_t t_s, std::vector<double> signals) {
  Step o{};
  int32_t conditioned[2] = {-1, -1};
  sdk::ArbitrationInput in{t_s * 1'000'000, nullptr, 0, signals.data(), signals.size()};
  sdk::ArbitrationOutput out{o.mv, o.winner, 2, conditioned};
  c.step(in, out);
  return o;
}

}  // namespace

TEST_CASE("llm_monolith: the answer schema has one whole percent per MV and a rationale") {
  const json s = LlmMonolith::answer_schema({"pump", "valve"}, 120);
  CHECK(s.at("additionalProperties") == false);
  CHECK(s.at("required") == json{"pump", "valve", "rationale"});
  CHECK(s.at("properties").at("pump").at("type") == "integer");
  CHECK(s.at("properties").at("pump").at("minimum") == 0);
  CHECK(s.at("properties").at("valve").at("maximum") == 100);
  CHECK(s.at("properties").at("rationale").at("maxLength") == 120);
}

TEST_CASE("llm_monolith: calls every llm_period, holds between calls, scales percent to the range") {
  Harness h;
  auto c = h.make();
  CHECK(c.describe() == json{{"elements", {"init", "llm_monolith"}}, {"llm_period_s", 10.0}});
  h.script.replies = {{ARCMAS_OK, R"({"pump": 40, "valve": 75, "rationale": "first"})"},
                      {ARCMAS_OK, "```json\n{\"pump\": 10, \"valve\": 0, \"rationale\": \"second\"}\n```"}};
  Step s = step(c, 0, {1.0, 30, 5, 1.2, 6});
  REQUIRE(h.script.requests.size() == 1);
  CHECK(c.log_step());
  CHECK(s.mv[0] == Approx(4.0));  // 40 % of 0..10 V
  CHECK(s.mv[1] == Approx(75.0));
  CHECK(s.winner[0] == 1);
  s = step(c, 2, {1.0, 30, 5, 1.2, 6});
  CHECK(h.script.requests.size() == 1);  // not a call instant: the command is held
  CHECK_FALSE(c.log_step());
  CHECK(s.mv[0] == Approx(4.0));
  s = step(c, 10, {1.1, 31, 5, 1.2, 6});
  REQUIRE(h.script.requests.size() == 2);
  CHECK(s.mv[0] == Approx(1.0));
  CHECK(s.mv[1] == Approx(0.0));
  const json counters = c.counters();
  CHECK(counters.at("controller_calls") == 2);
  CHECK(counters.at("fallthroughs") == 0);
}

TEST_CASE("llm_monolith: the request shows every CV, the bounds and defaults now, the previous command and history") {
  Harness h;
  auto c = h.make();
  h.script.replies = {{ARCMAS_OK, R"({"pump": 40, "valve": 75, "rationale": "a"})"},
                      {ARCMAS_OK, R"({"pump": 50, "valve": 70, "rationale": "b"})"},
                      {ARCMAS_OK, R"({"pump": 60, "valve": 65, "rationale": "c"})"},
                      {ARCMAS_OK, R"({"pump": 70, "valve": 60, "rationale": "d"})"}};
  for (int k = 0; k < 4; ++k) step(c, 10 * k, {1.0 + 0.1 * k, 30, 99, 1.2 + k, 6.0 - k});
  REQUIRE(h.script.requests.size() == 4);
  const json& r = h.script.requests[3];
  const std::string system = r.at("messages")[0].at("content");
  const std::string user = r.at("messages")[1].at("content");
  // The static part: the same bytes at every call.
  CHECK(system == h.script.requests[0].at("messages")[0].at("content").get<std::string>());
  CHECK(system.find("1. overflow: h <= a bound given at each step (h_max); helps: lower pump (pump)") != std::string::npos);
  CHECK(system.find("- pump (pump): from 0 to 10 V; answer a whole percent of that range (0 = 0 V, 100 = 10 V)") !=
        std::string::npos);
  CHECK(system.find("2. cool: q <= 40.00 degC; helps: raise valve") != std::string::npos);
  CHECK(system.find("\"pump\": <0-100>") != std::string::npos);
  // The variable part: t, every CV (never the disturbance), the scheduled
  // bound and default at this call, the previous command, two history rows.
  CHECK(user.find("t=30 s (0.01 h)") != std::string::npos);
  CHECK(user.find("h (level) = 1.300 m") != std::string::npos);
  CHECK(user.find("q = 30.00 degC") != std::string::npos);  // the plant's unit and format
  CHECK(user.find("99") == std::string::npos);
  CHECK(user.find("1. overflow: h <= 4.200 m (now 1.300 m: met)") != std::string::npos);
  CHECK(user.find("pump (pump) default now 30.0 % (3)") != std::string::npos);
  CHECK(user.find("prev: pump = 60.0 % (6 V), valve = 65.0 %") != std::string::npos);
  CHECK(user.find("t = 0 s") == std::string::npos);  // only the last two calls
  CHECK(user.find("t = 10 s: h = 1.100 m, q = 30.00 degC -> pump = 50.0 % (5 V), valve = 70.0 %") != std::string::npos);
  CHECK(user.find("t = 20 s: h = 1.200 m, q = 30.00 degC -> pump = 60.0 % (6 V), valve = 65.0 %") != std::string::npos);
  const json& ctx = r.at("context");
  CHECK(ctx.at("kind") == "monolith");
  CHECK(ctx.at("constraints")[0].at("bound") == Approx(4.2));
  CHECK(ctx.at("mvs")[0].at("default") == Approx(3.0));
  CHECK(ctx.at("mvs")[0].at("previous") == Approx(6.0));
  CHECK_FALSE(ctx.at("cvs").contains("d_in"));
}

TEST_CASE("llm_monolith: a failed, invalid or out-of-range answer holds the command and is counted") {
  Harness h;
  auto c = h.make();
  h.script.replies = {{ARCMAS_OK, R"({"pump": 40, "valve": 75, "rationale": "ok"})"},
                      {ARCMAS_ERROR, "timeout: no answer within the deadline"},
                      {ARCMAS_OK, R"({"pump": 4)"},
                      {ARCMAS_OK, R"({"pump": 40.5, "valve": 75, "rationale": "x"})"},
                      {ARCMAS_OK, R"({"pump": 40, "valve": 75, "rationale": "x", "extra": 1})"},
                      {ARCMAS_OK, R"({"pump": 140, "valve": 75, "rationale": "x"})"},
                      {ARCMAS_ERROR, "HTTP 500: server error"}};
  const std::vector<double> sig{1.0, 30, 5, 1.2, 6};
  step(c, 0, sig);
  std::vector<std::string> reasons;
  for (int k = 1; k <= 6; ++k) {
    const Step s = step(c, 10 * k, sig);
    CHECK(s.mv[0] == Approx(4.0));
    CHECK(s.mv[1] == Approx(75.0));
    reasons.push_back(c.record().at("fallback_reason").get<std::string>());
    CHECK(c.record().at("held").at("pump") == Approx(4.0));
  }
  CHECK(reasons == std::vector<std::string>{"timeout", "malformed_json", "schema", "schema", "out_of_range", "http_status"});
  const json n = c.counters();
  CHECK(n.at("controller_calls") == 7);
  CHECK(n.at("fallthroughs") == 6);
  CHECK(n.at("schema_failures") == 4);
  CHECK(n.at("fallthroughs_timeout") == 1);
  CHECK(n.at("fallthroughs_schema") == 2);
}

TEST_CASE("llm_monolith: before its first valid answer it holds the initial MVs, reported as init") {
  Harness h;
  auto c = h.make();
  h.script.replies = {{ARCMAS_ERROR, "transport: connection refused"}};
  const Step s = step(c, 0, {1.0, 30, 5, 1.2, 6});
  CHECK(s.mv[0] == 3.0);
  CHECK(s.mv[1] == 50.0);
  CHECK(s.winner[0] == 0);
}

TEST_CASE("llm_monolith: bad parameters name their key") {
  Harness h;
  auto expect = [&](json p, const std::string& key) {
    try {
      h.make(p);
      FAIL("accepted");
    } catch (const sdk::ParamError& e) {
      CHECK(e.key() == key);
    }
  };
  json p = params();
  p["mvs"].erase("valve");
  expect(p, "mvs.valve");
  p = params();
  p["constraints"][0]["cv"] = "d_in";  // a disturbance is not a measured CV
  expect(p, "constraints.0.cv");
  p = params();
  p["constraints"][1]["rank"] = 1;
  expect(p, "constraints.1.rank");
  p = params();
  p["llm_period"] = 3;  // not a multiple of the 2 s period
  expect(p, "llm_period");
  p = params();
  p["mvs"]["pump"]["range"] = {5, 5};
  expect(p, "mvs.pump.range");
  p = params();
  p["mvs"]["pump"]["range"] = {0, 15};  // wider than the plant's 0..12 V
  expect(p, "mvs.pump.range");
}

TEST_CASE("llm_monolith: without a range or unit in the params, the plant's are used") {
  Harness h;
  json p = params();
  p["mvs"]["pump"].erase("range");
  p["mvs"]["pump"].erase("unit");
  auto m = h.make(p);
  h.script.replies = {{ARCMAS_OK, R"({"pump": 50, "valve": 50, "rationale": "half"})"}};
  Step s = step(m, 0, {1.0, 30, 5, 1.2, 6});
  REQUIRE(h.script.requests.size() == 1);
  CHECK(s.mv[0] == Approx(6.0));
  // The prompt names the plant's unit.
  CHECK_THAT(h.script.requests[0].dump(), Catch::Contains("from 0 to 12 V"));
}
