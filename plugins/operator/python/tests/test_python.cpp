#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <pybind11/embed.h>

#include "poll_context.hpp"
#include "python.hpp"

using arcmas::plugins::PythonOperator;
using nlohmann::json;
namespace sdk = arcmas::sdk;
namespace rule = arcmas::plugins::rule;

namespace {

/** A host that records what the plugin reports and answers LLM calls
 *  with {"u": 12.5}. */
struct FakeHost {
  std::vector<std::pair<int, std::string>> logs;
  std::vector<std::pair<std::string, std::string>> param_errors;
  std::vector<std::string> requests, backends;
  std::string text = R"({"u": 12.5})";
  int32_t status = ARCMAS_OK;
  arcmas_host raw{};

  FakeHost() {
    raw.struct_size = sizeof(arcmas_host);
    raw.ctx = this;
    raw.log = [](void* ctx, int32_t level, const char* m) { static_cast<FakeHost*>(ctx)->logs.emplace_back(level, m); };
    raw.param_error = [](void* ctx, const char* key, const char* m) {
      static_cast<FakeHost*>(ctx)->param_errors.emplace_back(key, m);
    };
    raw.call_llm2 = [](void* ctx, const char* backend, const char* request, arcmas_llm_reply2* reply) -> int32_t {
      auto& self = *static_cast<FakeHost*>(ctx);
      self.backends.emplace_back(backend);
      self.requests.emplace_back(request);
      reply->status = self.status;
      reply->reason = self.status == ARCMAS_OK ? ARCMAS_LLM_REASON_NONE : ARCMAS_LLM_REASON_TIMEOUT;
      reply->text = self.text.c_str();
      reply->error = self.status == ARCMAS_OK ? "" : "too slow";
      reply->latency_s = 0.1;
      reply->attempts = 1;
      reply->request_hash = "h1";
      return self.status;
    };
  }
  std::size_t warnings() const {
    std::size_t n = 0;
    for (const auto& l : logs) n += l.first == ARCMAS_LOG_WARN;
    return n;
  }
};

// Signal order: C, T, sp_tc_5
sdk::Context context(const std::string& name = "tc_5", double initial_u = 50.0) {
  json signal_info = json::object();
  for (const char* s : {"C", "T", "sp_tc_5"}) signal_info[s] = {{"unit", ""}, {"format", ".4g"}};
  return sdk::Context(json{{"name", name},
                           {"mv", "u1"},
                           {"signals", {"C", "T", "sp_tc_5"}},
                           {"signal_info", signal_info},
                           {"mv_info", {{"u1", {{"unit", "%"}, {"format", ".2f"}, {"min", 0.0}, {"max", 100.0}}}}},
                           {"period_s", 60.0},
                           {"sample_period_s", 2.0},
                           {"initial_u", initial_u},
                           {"seed", 1},
                           {"prompts", json::object()},
                           {"dir", ARCMAS_TEST_AGENTS_DIR}});
}

json params(const std::string& module, const std::string& cls, const json& extra = json::object()) {
  json p = {{"module", module}, {"class", cls}, {"cv", "T"}, {"sp", "sp_tc_5"}, {"constraint", "lower"},
            {"u_idle", 100.0}, {"u_saturate", 0.0}, {"pb", 1.0}, {"rate_max", 10.0}};
  p.update(extra);
  return p;
}

struct Agent {
  FakeHost fake;
  sdk::Host host{&fake.raw};
  PythonOperator op;
  Agent(const json& p, const std::string& name = "tc_5") : op(sdk::Params(p), context(name), host) {}
  sdk::Proposal poll(double t_s, double T, double sp = 5.0) {
    const double signals[] = {800.0, T, sp};
    return op.propose(sdk::Observation{static_cast<arcmas::SimTime>(t_s * 1e6), signals, 3});
  }
};

/** A ParamError's key and message from constructing an agent with @p p. */
std::pair<std::string, std::string> param_error_of(const json& p) {
  FakeHost fake;
  sdk::Host host(&fake.raw);
  try {
    PythonOperator op(sdk::Params(p), context(), host);
  } catch (const sdk::ParamError& e) {
    return {e.key(), e.what()};
  }
  return {"", "no error"};
}

}  // namespace

TEST_CASE("a Python agent with the rule's law proposes the rule operator's values bit for bit") {
  Agent a(params("rule_agent", "RuleAgent", {{"path", ARCMAS_TEST_EXAMPLES_DIR}}));
  rule::Identity id = a.op.identity();
  rule::Law ref(id.law, 50.0);
  // A walk through the band and out of it on both sides, slewed and not.
  const std::vector<double> temps = {7.0, 5.3, 5.1, 4.9, 4.7, 4.2, 3.0, 4.6, 5.49, 5.51, 6.0, 4.99, 5.0};
  int differing_modes = 0;
  for (std::size_t k = 0; k < temps.size(); ++k) {
    const sdk::Proposal p = a.poll(60.0 * static_cast<double>(k), temps[k]);
    const rule::Step s = ref.poll(temps[k], 5.0);
    const double u = ref.finish(s.u_A);
    ref.note_sent(u);
    INFO("poll " << k << ": T = " << temps[k]);
    CHECK(std::memcmp(&p.u, &u, sizeof u) == 0);
    CHECK(p.mode == s.mode);
    differing_modes += p.mode != rule::kIdle;
  }
  CHECK(differing_modes > 3);  // the walk left IDLE: the comparison saw the band
  CHECK(a.op.counters()["python_fallthroughs"] == 0);
  CHECK(a.op.counters()["python_polls"] == temps.size());
}

TEST_CASE("the agent's context holds the values an llm agent's templates receive, by name") {
  Agent a(params("probe", "Echo"), "ctx_probe");
  // The same polls through the poll context the llm operator fills.
  const rule::Identity id = a.op.identity();
  rule::Law law(id.law, 50.0);
  rule::PollContext ref(id, 12, 5, false, law.u_prev());
  std::vector<json> expected;
  const std::vector<double> temps = {5.2, 4.8, 4.9, 6.0};
  for (std::size_t k = 0; k < temps.size(); ++k) {
    const arcmas::SimTime t = static_cast<arcmas::SimTime>(k) * 60'000'000;
    const sdk::Proposal p = a.poll(60.0 * static_cast<double>(k), temps[k]);
    const rule::Step s = law.poll(temps[k], 5.0);
    ref.poll(t, s, law);
    expected.push_back(ref.context_json());
    ref.answered(p.mode);
    law.note_sent(p.u);
    ref.sent(p.u, temps[k], p.mode);
  }
  pybind11::gil_scoped_acquire gil;
  std::vector<json> seen;
  for (const auto& item : pybind11::module_::import("probe").attr("SEEN")) {
    const auto pair = item.cast<pybind11::tuple>();
    if (pair[0].cast<std::string>() != "ctx_probe") continue;
    const std::string text = pybind11::module_::import("json").attr("dumps")(pair[1]).cast<std::string>();
    seen.push_back(json::parse(text));
  }
  REQUIRE(seen.size() == temps.size());
  for (std::size_t k = 0; k < temps.size(); ++k) {
    INFO("poll " << k);
    CHECK(seen[k] == expected[k]);
    // Every value but Lever C's three: a python agent has no Lever C.
    CHECK(seen[k].size() == rule::PollContext::kSlotCount - 3);
    CHECK_FALSE(seen[k].contains("hysteresis"));
    CHECK_FALSE(seen[k].contains("mode_in_force"));
    CHECK_FALSE(seen[k].contains("continuous_target"));
  }
  CHECK(seen[3]["answered_modes"] == "AAA?");
  CHECK(seen[3]["prev_request"] == 42.0);
  CHECK(seen[0]["name"] == "ctx_probe");
}

TEST_CASE("answers go through the same shaping as a native agent's: clip to the MV's range, slew, Lever B") {
  Agent a(params("probe", "Echo", {{"options", {{"u", 250.0}}}}));
  CHECK(a.poll(0.0, 5.0).u == 100.0);  // clipped to the MV's range; the first request is not slewed
  // 10 %/min at a 60 s poll: at most 10 points from the previous proposal.
  Agent b(params("probe", "Echo", {{"options", {{"us", {90.0, 10.0, 10.0}}}}}));
  CHECK(b.poll(0.0, 5.0).u == 90.0);
  CHECK(b.poll(60.0, 5.0).u == 80.0);
  CHECK(b.poll(120.0, 5.0).u == 70.0);
  CHECK(b.op.record()["u"] == 10.0);
  CHECK(b.op.record()["u_answered"] == 70.0);
  // With Lever B on, the plugin adds the memory term to the answer, as the
  // llm operator does: T below its lower limit integrates, and the fan's
  // request (which falls to satisfy the constraint) goes below the answer.
  Agent c(params("probe", "Echo", {{"lever_b", true}, {"Ti", 600}, {"options", {{"u", 50.0}}}}));
  c.poll(0.0, 4.5);
  const double u = c.poll(60.0, 4.5).u;
  CHECK(u < 50.0);
  CHECK(c.op.record()["u_extra"].get<double>() == Approx(u - 50.0));
}

TEST_CASE("hostile agents fall through to the rule value, each counted under its reason") {
  struct Case {
    const char* cls;
    const char* reason;
    const char* says;
  };
  const std::vector<Case> cases = {{"Raises", "exception", "ValueError: no answer today"},
                                   {"ReturnsNan", "not_finite", "'u' is nan"},
                                   {"ReturnsString", "not_a_mapping", "returned a str"},
                                   {"MissesKey", "missing_key", "no 'u'"},
                                   {"UnknownMode", "unknown_mode", "'MAYBE'"},
                                   {"StringU", "wrong_type", "'u' is a str"},
                                   {"ImportsInPropose", "exception", "ModuleNotFoundError"}};
  for (const auto& c : cases) {
    INFO(c.cls);
    Agent a(params("hostile", c.cls));
    rule::Law ref(a.op.identity().law, 50.0);
    for (int k = 0; k < 3; ++k) {
      const double T = 5.0 - 0.2 * k;
      const sdk::Proposal p = a.poll(60.0 * k, T);
      const rule::Step s = ref.poll(T, 5.0);
      const double u = ref.finish(s.u_A);
      ref.note_sent(u);
      CHECK(p.u == u);
      CHECK(p.mode == s.mode);
    }
    const json r = a.op.record();
    CHECK(r["fallback"] == true);
    CHECK(r["fallback_reason"] == c.reason);
    CHECK_THAT(r["error"].get<std::string>(), Catch::Contains(c.says));
    const json n = a.op.counters();
    CHECK(n["python_fallthroughs"] == 3);
    CHECK(n[std::string("python_fallthroughs_") + c.reason] == 3);
    CHECK(a.fake.warnings() == 3);
  }
}

TEST_CASE("a module whose own import fails falls through at every poll with reason import") {
  Agent a(params("broken_import", "Agent"));
  a.poll(0.0, 5.0);
  a.poll(60.0, 4.0);
  CHECK(a.op.record()["fallback_reason"] == "import");
  CHECK_THAT(a.op.record()["error"].get<std::string>(), Catch::Contains("arcmas_missing_dependency"));
  CHECK(a.op.counters()["python_fallthroughs_import"] == 2);
}

TEST_CASE("a module, class or method that is not there, or options the class refuses, are located errors") {
  auto e = param_error_of(params("arcmas_no_such_agent_module", "X"));
  CHECK(e.first == "module");
  CHECK_THAT(e.second, Catch::Contains("no Python module 'arcmas_no_such_agent_module'"));
  e = param_error_of(params("hostile", "Nobody"));
  CHECK(e.first == "class");
  CHECK_THAT(e.second, Catch::Contains("has no 'Nobody'"));
  e = param_error_of(params("hostile", "NoPropose"));
  CHECK(e.first == "class");
  CHECK_THAT(e.second, Catch::Contains("no method propose"));
  e = param_error_of(params("hostile", "BadOptions", {{"options", {{"k", 1}}}}));
  CHECK(e.first == "options");
  CHECK_THAT(e.second, Catch::Contains("KeyError"));
  e = param_error_of(params("probe", "Echo", {{"path", "no_such_folder"}}));
  CHECK(e.first == "path");
}

TEST_CASE("host.call_llm reaches the host's backend with the request as sorted JSON, and answers the agent") {
  Agent a(params("probe", "Asks", {{"options", {{"backend", "operator"}}}}));
  const sdk::Proposal p = a.poll(0.0, 5.0);
  REQUIRE(a.fake.requests.size() == 1);
  CHECK(a.fake.backends[0] == "operator");
  CHECK(a.fake.requests[0] == R"({"a":[1,2],"b":1,"context":{"y":5.0}})");
  CHECK(p.u == 12.5);
  CHECK(a.op.record()["llm_calls"] == 1);
  CHECK(a.op.counters()["python_llm_calls"] == 1);
  // A failed call is the agent's to handle: this one raises, and falls through.
  a.fake.status = ARCMAS_ERROR;
  a.poll(60.0, 5.0);
  CHECK(a.op.record()["fallback_reason"] == "exception");
  CHECK_THAT(a.op.record()["error"].get<std::string>(), Catch::Contains("timeout: too slow"));
}

TEST_CASE("a backend's fatal failure stops the run") {
  Agent a(params("probe", "Asks"));
  a.fake.status = ARCMAS_FATAL;
  CHECK_THROWS_WITH(a.poll(0.0, 5.0), Catch::Contains("cannot go on"));
}

TEST_CASE("max_wall_s: a call that takes longer fails, reported at the key") {
  Agent a(params("hostile", "Slow", {{"max_wall_s", 0.05}, {"options", {{"sleep_s", 0.2}}}}));
  CHECK_THROWS_WITH(a.poll(0.0, 5.0), Catch::Contains("more than max_wall_s"));
  REQUIRE(a.fake.param_errors.size() == 1);
  CHECK(a.fake.param_errors[0].first == "max_wall_s");
  // Without the limit the same agent is only slow.
  Agent b(params("hostile", "Slow", {{"options", {{"sleep_s", 0.01}}}}));
  CHECK(b.poll(0.0, 7.0).u == 100.0);
}

TEST_CASE("a safety override's guard replaces a differing answer by the rule value") {
  Agent a(params("probe", "Echo", {{"safety_override", true}, {"options", {{"u", 0.0}, {"mode", "SATURATED"}}}}));
  const sdk::Proposal p = a.poll(0.0, 8.0);  // well above the limit: the rule idles at 100
  CHECK(p.u == 100.0);
  CHECK(a.op.record()["guard_applied"] == true);
  CHECK(a.op.counters()["python_guard_overrides"] == 1);
}
