#include <catch2/catch.hpp>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "emulated.hpp"
#include "emulated_schema.hpp"

using arcmas::plugins::EmulatedBackend;
using nlohmann::json;
namespace sdk = arcmas::sdk;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

/** A state message laid out as the llm operator renders it. */
std::string state(const std::string& mode, double alpha, bool oscillating,
                  const std::string& drop = "") {
  char zone[160];
  std::snprintf(zone, sizeof zone,
                "  zone        : |v| = 0.210 vs PB/2 = 0.500, inside band (linear alpha = %.4f)\n",
                alpha);
  std::string s = "CURRENT STATE  (t = 600 s)\n"
                  "  measurement = 25.21 degC\n"
                  "  setpoint    = 25.00 degC\n"
                  "  v           = +0.210 degC (positive = unsafe side), trend = +0.010 degC/min\n";
  if (drop != "zone") s += zone;
  if (drop != "mode") s += "  recommended mode (from rule)  : " + mode + "\n";
  s += "  previous u_request  = 40.00 %\n"
       "\n"
       "RECENT HISTORY  (last 4 polls)\n"
       "  recommended modes : I A A ?\n"
       "  answered modes    : I A A ?\n"
       "  peak-to-peak: 0.300 degC     mode flips: 1\n";
  if (drop != "osc") s += oscillating ? "  oscillating: true\n" : "  oscillating: false\n";
  s += "\nReply with one JSON object {\"mode\", \"intensity\", \"rationale\"} and nothing else.";
  return s;
}

json request(const std::string& last_user, double timeout_s = -1) {
  json r = {{"messages",
             {{{"role", "system"}, {"content", "system prompt"}},
              {{"role", "user"}, {"content", state("SATURATED", 0.9, false)}},
              {{"role", "assistant"}, {"content", "Understood."}},
              {{"role", "user"}, {"content", last_user}}}},
            {"schema", {{"type", "object"}}},
            {"schema_name", "operator_output"},
            {"max_tokens", 200}};
  if (timeout_s >= 0) r["timeout_s"] = timeout_s;
  return r;
}

EmulatedBackend make(const json& params = json::object(), std::uint64_t seed = 1) {
  sdk::Host host(nullptr);
  return EmulatedBackend(sdk::Params(params), sdk::Context(json{{"name", "stub"}, {"seed", seed}}),
                         host);
}

json answer(EmulatedBackend& b, const std::string& last_user) {
  auto r = b.complete(request(last_user).dump());
  REQUIRE(r.ok);
  return json::parse(r.text);
}

/** The operator_output schema, checked by hand. */
bool schema_valid(const json& a) {
  return a.is_object() && a.size() == 3 && a.contains("mode") && a["mode"].is_string() &&
         (a["mode"] == "IDLE" || a["mode"] == "ACTIVE" || a["mode"] == "SATURATED") &&
         a.contains("intensity") && a["intensity"].is_number() && a["intensity"] >= 0 &&
         a["intensity"] <= 1 && a.contains("rationale") && a["rationale"].is_string() &&
         a["rationale"].get<std::string>().size() <= 200;
}

}  // namespace

TEST_CASE("each anchor line is read") {
  auto r = EmulatedBackend::read_state(state("ACTIVE", 0.4213, false));
  CHECK(r.mode == std::optional<std::string>("ACTIVE"));
  REQUIRE(r.alpha);
  CHECK(*r.alpha == Approx(0.4213));
  CHECK(r.oscillating == std::optional<bool>(false));
  CHECK(EmulatedBackend::read_state(state("IDLE", 0, true)).oscillating == std::optional<bool>(true));
  CHECK_FALSE(EmulatedBackend::read_state(state("ACTIVE", 0.5, false, "mode")).mode);
  CHECK_FALSE(EmulatedBackend::read_state(state("ACTIVE", 0.5, false, "zone")).alpha);
  CHECK_FALSE(EmulatedBackend::read_state(state("ACTIVE", 0.5, false, "osc")).oscillating);
  // "recommended modes : ..." in the history is not the rule's line.
  CHECK_FALSE(EmulatedBackend::read_state("  recommended modes : I A S ?\n").mode);
  CHECK_FALSE(EmulatedBackend::read_state("  recommended mode (from rule)  : HIGH\n").mode);
}

TEST_CASE("the answer follows the rule's mode with alpha rounded to 4 decimals") {
  auto b = make();
  auto a = answer(b, state("ACTIVE", 0.123456, false));
  CHECK(a["mode"] == "ACTIVE");
  CHECK(a["intensity"].get<double>() == 0.1235);
  CHECK(a["rationale"] == "[emulated] CV inside the band; bind proportionally.");
  CHECK(schema_valid(a));
  for (const char* m : {"IDLE", "SATURATED"}) {
    auto x = answer(b, state(m, 1.0, false));
    CHECK(x["mode"] == m);
    CHECK_THAT(x["rationale"].get<std::string>(), Catch::StartsWith("[emulated] "));
    CHECK(schema_valid(x));
  }
  // Field order as a model would write it.
  CHECK_THAT(b.complete(request(state("IDLE", 0, false)).dump()).text,
             Catch::StartsWith("{\"mode\":\"IDLE\",\"intensity\":0.0"));
}

TEST_CASE("only the last user message is read") {
  auto b = make();
  // The earlier user message says SATURATED; the last one says IDLE.
  CHECK(answer(b, state("IDLE", 0.0, false))["mode"] == "IDLE");
}

TEST_CASE("an oscillating loop gets a moderate ACTIVE answer") {
  auto b = make();
  auto a = answer(b, state("SATURATED", 1.0, true));
  CHECK(a == json{{"mode", "ACTIVE"},
                  {"intensity", 0.5},
                  {"rationale", "[emulated] oscillating; hold a moderate action."}});
}

TEST_CASE("a missing anchor line gives a schema-valid IDLE that says so") {
  auto b = make();
  for (const char* drop : {"mode", "zone", "osc"}) {
    auto a = answer(b, state("ACTIVE", 0.7, false, drop));
    CHECK(a["mode"] == "IDLE");
    CHECK(a["intensity"] == 0);
    CHECK_THAT(a["rationale"].get<std::string>(),
               Catch::StartsWith("[emulated] request lacks the"));
    CHECK(schema_valid(a));
  }
  auto a = answer(b, "no state at all");
  CHECK_THAT(a["rationale"].get<std::string>(),
             Catch::Contains("recommended mode") && Catch::Contains("linear alpha") &&
                 Catch::Contains("oscillating"));
  CHECK(schema_valid(a));
}

TEST_CASE("the reply carries one attempt and the configured latency") {
  auto b = make({{"latency_s", 1.25}});
  auto r = b.complete(request(state("ACTIVE", 0.5, false)).dump());
  CHECK(r.ok);
  CHECK(r.attempts == 1);
  CHECK(r.latency_s == 1.25);
}

TEST_CASE("the same request and seed give the same answer, whatever timeout_s") {
  const json params = {{"fault_malformed", 0.25}, {"fault_schema", 0.25}, {"fault_wrong_mode", 0.25}};
  auto b1 = make(params, 5), b2 = make(params, 5);
  for (int i = 0; i < 50; ++i) {
    const std::string s = state("ACTIVE", i / 50.0, false);
    auto x = b1.complete(request(s).dump());
    auto y = b2.complete(request(s, 1.0 + i).dump());
    CHECK(x.ok == y.ok);
    CHECK(x.text == y.text);
  }
}

TEST_CASE("fault rates of 0.3 give about 30 % faults, the same ones twice") {
  auto run = [](const json& params, std::uint64_t seed) {
    auto b = make(params, seed);
    std::vector<std::string> out;
    for (int i = 0; i < 1000; ++i) {
      auto r = b.complete(request(state("ACTIVE", i / 1000.0, false)).dump());
      out.push_back(r.ok ? r.text : "ERROR " + r.error);
    }
    return out;
  };
  auto clean = run(json::object(), 7);
  struct Case {
    const char* key;
    std::function<bool(const std::string& got, const std::string& clean)> is_fault;
  };
  const std::vector<Case> cases = {
      {"fault_timeout", [](const std::string& g, const std::string&) {
         return g == "ERROR timeout (emulated)";
       }},
      {"fault_malformed", [](const std::string& g, const std::string&) {
         return json::parse(g, nullptr, false).is_discarded();
       }},
      {"fault_schema", [](const std::string& g, const std::string&) {
         auto j = json::parse(g, nullptr, false);
         return !j.is_discarded() && !schema_valid(j) && j["mode"] == "HIGH";
       }},
      {"fault_wrong_mode", [](const std::string& g, const std::string& c) {
         auto j = json::parse(g, nullptr, false);
         return schema_valid(j) && j["mode"] != json::parse(c)["mode"];
       }},
  };
  for (const auto& c : cases) {
    SECTION(c.key) {
      const json params = {{c.key, 0.3}};
      auto first = run(params, 7), second = run(params, 7), other_seed = run(params, 8);
      int faults = 0, other_faults = 0;
      for (std::size_t i = 0; i < first.size(); ++i) {
        const bool f = first[i] != clean[i];
        if (f) {
          ++faults;
          CHECK(c.is_fault(first[i], clean[i]));
        }
        if (other_seed[i] != clean[i]) ++other_faults;
      }
      CHECK(first == second);
      CHECK(first != other_seed);
      CHECK(faults > 240);
      CHECK(faults < 360);
      CHECK(other_faults > 240);
      CHECK(other_faults < 360);
    }
  }
}

TEST_CASE("the fault kinds have the documented shapes") {
  const std::string s = state("IDLE", 0.2, false);
  SECTION("malformed") {
    auto r = make({{"fault_malformed", 1.0}}).complete(request(s).dump());
    CHECK(r.ok);
    CHECK(r.text == "{\"mode\": \"IDL");
  }
  SECTION("schema") {
    auto j = json::parse(make({{"fault_schema", 1.0}}).complete(request(s).dump()).text);
    CHECK(j["mode"] == "HIGH");
    CHECK(j["intensity"] == 3);
  }
  SECTION("wrong mode") {
    auto b = make({{"fault_wrong_mode", 1.0}});
    CHECK(json::parse(b.complete(request(s).dump()).text)["mode"] == "SATURATED");
    CHECK(json::parse(b.complete(request(state("SATURATED", 1, false)).dump()).text)["mode"] ==
          "IDLE");
    auto a = json::parse(b.complete(request(state("ACTIVE", 0.4, false)).dump()).text);
    CHECK(a["mode"] == "SATURATED");
    CHECK(schema_valid(a));
    CHECK_THAT(a["rationale"].get<std::string>(), Catch::StartsWith("[emulated] "));
  }
  SECTION("timeout") {
    auto r = make({{"fault_timeout", 1.0}}).complete(request(s).dump());
    CHECK_FALSE(r.ok);
    CHECK_FALSE(r.fatal);
    CHECK(r.error == "timeout (emulated)");
  }
}

TEST_CASE("bad rates are ParamErrors") {
  auto key_of = [](const json& p) {
    try {
      make(p);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return std::string("<none>");
  };
  CHECK(key_of({{"fault_schema", 1.5}}) == "fault_schema");
  CHECK(key_of({{"fault_timeout", -0.1}}) == "fault_timeout");
  CHECK(key_of({{"fault_timeout", 0.6}, {"fault_malformed", 0.6}}) == "fault_wrong_mode");
  CHECK(key_of({{"latency_s", -1}}) == "latency_s");
  CHECK(key_of({{"fault_timeout", 0.5}, {"fault_malformed", 0.5}}) == "<none>");
}

TEST_CASE("concurrent calls give the same answers as sequential ones") {
  auto b = make({{"fault_malformed", 0.3}, {"fault_wrong_mode", 0.3}}, 11);
  std::vector<std::string> reqs, seq;
  for (int i = 0; i < 60; ++i) {
    reqs.push_back(request(state("ACTIVE", i / 60.0, false)).dump());
    seq.push_back(b.complete(reqs.back()).text);
  }
  std::vector<std::string> par(reqs.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t)
    threads.emplace_back([&, t] {
      for (std::size_t i = static_cast<std::size_t>(t); i < reqs.size(); i += 6)
        par[i] = b.complete(reqs[i]).text;
    });
  for (auto& t : threads) t.join();
  CHECK(par == seq);
}

TEST_CASE("the plugin works through its C descriptor") {
  const auto* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_LLM);
  CHECK(std::string(d->name) == "emulated");
  void* inst = d->create(nullptr, "{}", R"({"name":"stub","seed":3})");
  REQUIRE(inst);
  const auto* vt = static_cast<const arcmas_llm_vtable*>(d->vtable);
  arcmas_llm_reply reply{};
  const std::string req = request(state("SATURATED", 1.0, false)).dump();
  CHECK(vt->complete(inst, req.c_str(), &reply) == ARCMAS_OK);
  CHECK(json::parse(reply.text)["mode"] == "SATURATED");
  CHECK(reply.attempts == 1);
  d->destroy(inst);
}

TEST_CASE("the parameter schema is a strict draft-07 object with described keys") {
  const json s = json::parse(emulated_param_schema);
  CHECK(s["$schema"] == "http://json-schema.org/draft-07/schema#");
  CHECK(s["additionalProperties"] == false);
  for (const auto& [k, v] : s["properties"].items()) CHECK(v.contains("description"));
}
