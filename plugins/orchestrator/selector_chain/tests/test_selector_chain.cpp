#include <catch2/catch.hpp>

#include <map>
#include <string>
#include <vector>

#include "selector_chain.hpp"

using arcmas::plugins::SelectorChain;
using nlohmann::json;
namespace sdk = arcmas::sdk;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

// Agents deliberately declared in another order than the network lists them.
const std::vector<std::pair<std::string, std::string>> kAgents{
    {"tc_heater", "u2"}, {"cc_1000", "u1"}, {"tc_5", "u1"}, {"tc_20", "u1"}, {"tc_0", "u1"}, {"cc_3000", "u1"}};

json context_json() {
  json agents = json::array();
  for (const auto& [n, mv] : kAgents) agents.push_back({{"name", n}, {"mv", mv}});
  return {{"name", "selector_chain"},
          {"signals", {"C", "T", "u0"}},
          {"period_s", 10.0},
          {"agents", agents},
          {"mvs", {"u1", "u2"}},
          {"initial_mv", {{"u1", 0.0}, {"u2", 0.0}}}};
}

json paper_chain() {
  return {{"mvs",
           {{"u1",
             {{{"init", "u0"}},
              {{"min", {"tc_5"}}},
              {{"max", {"cc_1000", "tc_20"}}},
              {{"min", {"tc_0"}}},
              {{"max", {"cc_3000"}}},
              {{"clip", {0, 100}}}}},
            {"u2", {{{"direct", "tc_heater"}}, {{"clip", {0, 100}}}}}}}};
}

SelectorChain make(const json& params = paper_chain()) {
  sdk::Host host(nullptr);
  return SelectorChain(sdk::Params(params), sdk::Context(context_json()), host);
}

struct Result {
  double u1, u2;
  std::string w1, w2;
  std::string c1, c2;  // the conditioning stage that changed the value, "" for none
};

// Proposals by agent name; any agent not given proposes a neutral value that
// never wins (between the running value's usual bounds).
Result run(SelectorChain& sc, double u0, std::map<std::string, double> p) {
  std::vector<double> proposals;
  for (const auto& [n, mv] : kAgents) proposals.push_back(p.at(n));
  std::vector<double> signals{800.0, 12.0, u0};
  double mv[2];
  int32_t winner[2];
  int32_t conditioned[2] = {-1, -1};
  sdk::ArbitrationInput in{0, proposals.data(), proposals.size(), signals.data(), signals.size()};
  sdk::ArbitrationOutput out{mv, winner, 2, conditioned};
  sc.arbitrate(in, out);
  auto name = [&](int32_t c) { return c < 0 ? std::string() : sc.elements().at(static_cast<std::size_t>(c)); };
  return {mv[0], mv[1], sc.elements().at(winner[0]), sc.elements().at(winner[1]), name(conditioned[0]),
          name(conditioned[1])};
}

// A baseline where u0 (50) wins u1 and the heater wins u2.
std::map<std::string, double> idle() {
  return {{"tc_5", 80.0}, {"cc_1000", 10.0}, {"tc_20", 20.0}, {"tc_0", 90.0}, {"cc_3000", 0.0}, {"tc_heater", 30.0}};
}

std::map<std::string, double> with(std::map<std::string, double> p,
                                   std::map<std::string, double> changes) {
  for (const auto& [k, v] : changes) p[k] = v;
  return p;
}

std::pair<std::string, std::string> error_of(const json& params) {
  try {
    make(params);
  } catch (const sdk::ParamError& e) {
    return {e.key(), e.what()};
  }
  return {"<no error>", ""};
}

}  // namespace

TEST_CASE("selector_chain: elements in order of appearance, clip last and a conditioning stage") {
  auto sc = make();
  const json d = sc.describe();
  CHECK(d["elements"] == json{"u0", "tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater", "clip"});
  CHECK(d["conditioning"] == json{"clip"});
  json p = paper_chain();
  p["mvs"]["u1"].push_back({{"rate_limit", 30}});
  CHECK(make(p).describe()["conditioning"] == json{"clip", "rate_limit"});
}

TEST_CASE("selector_chain: describe() gives each stage's selector and members by priority, a clip's bounds") {
  const json net = make().describe()["network"];
  CHECK(net["u1"] == json::parse(R"([
    {"stage": 0, "selector": "init", "members": ["u0"]},
    {"stage": 1, "selector": "min", "members": ["tc_5"]},
    {"stage": 2, "selector": "max", "members": ["cc_1000", "tc_20"]},
    {"stage": 3, "selector": "min", "members": ["tc_0"]},
    {"stage": 4, "selector": "max", "members": ["cc_3000"]},
    {"stage": 5, "selector": "clip", "members": [], "lo": 0, "hi": 100}])"));
  json p = paper_chain();
  p["mvs"]["u2"].push_back({{"rate_limit", 30}});
  CHECK(make(p).describe()["network"]["u2"] == json::parse(R"([
    {"stage": 0, "selector": "direct", "members": ["tc_heater"]},
    {"stage": 1, "selector": "clip", "members": [], "lo": 0, "hi": 100},
    {"stage": 2, "selector": "rate_limit", "members": []}])"));
  // A constant init gives its value (the host reads the request of an init that wins).
  p["mvs"]["u1"][0] = {{"init", 42.0}};
  CHECK(make(p).describe()["network"]["u1"][0] == json::parse(R"({"stage": 0, "selector": "init", "members": ["init"], "value": 42})"));
}

TEST_CASE("selector_chain: each stage of the paper's chain can win") {
  auto sc = make();
  auto r = run(sc, 50.0, idle());
  CHECK((r.u1 == 50.0 && r.w1 == "u0"));
  CHECK((r.u2 == 30.0 && r.w2 == "tc_heater"));

  r = run(sc, 50.0, with(idle(), {{"tc_5", 30.0}}));
  CHECK((r.u1 == 30.0 && r.w1 == "tc_5"));

  r = run(sc, 50.0, with(idle(), {{"tc_5", 30.0}, {"cc_1000", 60.0}, {"tc_20", 40.0}}));
  CHECK((r.u1 == 60.0 && r.w1 == "cc_1000"));

  r = run(sc, 50.0, with(idle(), {{"cc_1000", 60.0}, {"tc_20", 70.0}}));
  CHECK((r.u1 == 70.0 && r.w1 == "tc_20"));

  r = run(sc, 50.0, with(idle(), {{"cc_1000", 60.0}, {"tc_20", 70.0}, {"tc_0", 20.0}}));
  CHECK((r.u1 == 20.0 && r.w1 == "tc_0"));

  r = run(sc, 50.0, with(idle(), {{"tc_0", 20.0}, {"cc_3000", 95.0}}));
  CHECK((r.u1 == 95.0 && r.w1 == "cc_3000"));

  // The per-stage winners of that last arbitration.
  CHECK(sc.record() == json{{"u1", {"u0", "u0", "u0", "tc_0", "cc_3000", "cc_3000"}},
                            {"u2", {"tc_heater", "tc_heater"}}});
}

TEST_CASE("selector_chain: the hand-written record is record().dump() byte for byte") {
  auto sc = make();
  std::string text;
  sc.write_record(text);
  CHECK(text == sc.record().dump());  // before the first arbitration: nulls
  CHECK_THAT(text, Catch::Contains("null"));
  const std::vector<std::map<std::string, double>> cases{
      idle(), with(idle(), {{"tc_5", 30.0}}), with(idle(), {{"cc_1000", 60.0}, {"tc_20", 70.0}, {"tc_0", 20.0}}),
      with(idle(), {{"cc_3000", 120.0}, {"tc_heater", -10.0}})};
  for (const auto& c : cases) {
    run(sc, 50.0, c);
    text.clear();
    sc.write_record(text);
    CHECK(text == sc.record().dump());
  }
  // MVs whose plant order is not dump()'s sorted key order.
  json ctx = context_json();
  ctx["mvs"] = {"u2", "u1"};
  sdk::Host host(nullptr);
  SelectorChain reversed(sdk::Params(paper_chain()), sdk::Context(ctx), host);
  std::vector<double> proposals(kAgents.size(), 50.0), signals{0.0, 0.0, 40.0}, mv(2);
  std::vector<int32_t> winners(2), conditioned(2, -1);
  sdk::ArbitrationInput in{0, proposals.data(), proposals.size(), signals.data(), signals.size()};
  sdk::ArbitrationOutput out{mv.data(), winners.data(), mv.size(), conditioned.data()};
  reversed.arbitrate(in, out);
  text.clear();
  reversed.write_record(text);
  CHECK(text == reversed.record().dump());
  CHECK(text.rfind("{\"u1\":", 0) == 0);
}

TEST_CASE("selector_chain: on a tie the earlier element keeps the MV") {
  auto sc = make();
  auto r = run(sc, 50.0, with(idle(), {{"tc_5", 50.0}}));
  CHECK((r.u1 == 50.0 && r.w1 == "u0"));
  r = run(sc, 50.0, with(idle(), {{"cc_1000", 60.0}, {"tc_20", 60.0}}));
  CHECK((r.u1 == 60.0 && r.w1 == "cc_1000"));
  r = run(sc, 50.0, with(idle(), {{"cc_1000", 60.0}, {"tc_0", 60.0}}));
  CHECK((r.u1 == 60.0 && r.w1 == "cc_1000"));
  r = run(sc, 50.0, with(idle(), {{"tc_20", 70.0}, {"cc_3000", 70.0}}));
  CHECK((r.u1 == 70.0 && r.w1 == "tc_20"));
}

TEST_CASE("selector_chain: clip conditions the winner's value and is reported only when it changes it") {
  auto sc = make();
  auto r = run(sc, 50.0, with(idle(), {{"cc_3000", 120.0}}));
  CHECK((r.u1 == 100.0 && r.w1 == "cc_3000" && r.c1 == "clip"));
  r = run(sc, 50.0, with(idle(), {{"cc_3000", 100.0}}));
  CHECK((r.u1 == 100.0 && r.w1 == "cc_3000" && r.c1.empty()));
  const auto low = with(idle(), {{"cc_1000", -20.0}, {"tc_20", -20.0}, {"cc_3000", -10.0}});
  r = run(sc, -5.0, low);
  CHECK((r.u1 == 0.0 && r.w1 == "u0" && r.c1 == "clip"));
  r = run(sc, 0.0, low);
  CHECK((r.u1 == 0.0 && r.w1 == "u0" && r.c1.empty()));
  r = run(sc, 50.0, with(idle(), {{"tc_heater", -10.0}}));
  CHECK((r.u2 == 0.0 && r.w2 == "tc_heater" && r.c2 == "clip"));
  r = run(sc, 50.0, with(idle(), {{"tc_heater", 0.0}}));
  CHECK((r.u2 == 0.0 && r.w2 == "tc_heater" && r.c2.empty()));
  r = run(sc, 50.0, with(idle(), {{"tc_heater", 140.0}}));
  CHECK((r.u2 == 100.0 && r.w2 == "tc_heater" && r.c2 == "clip"));
  // record() still shows, stage by stage, what last changed the value.
  CHECK(sc.record()["u2"] == json{"tc_heater", "clip"});
}

TEST_CASE("selector_chain: a constant init") {
  json p = paper_chain();
  p["mvs"]["u1"][0] = {{"init", 42.0}};
  auto sc = make(p);
  CHECK(sc.elements().front() == "init");
  auto r = run(sc, 50.0, idle());
  CHECK((r.u1 == 42.0 && r.w1 == "init"));
}

TEST_CASE("selector_chain: rate_limit suppresses moves and is reported only when it acts") {
  json p = paper_chain();
  // 30 %/min at the fixture's 10 s period: at most 5 % per arbitration.
  p["mvs"]["u1"].push_back({{"rate_limit", 30}});
  auto sc = make(p);
  CHECK(sc.elements().back() == "rate_limit");
  // The last output starts at the context's initial MV, 0: 50 is
  // reached in steps of 5.
  auto r = run(sc, 50.0, idle());
  CHECK((r.u1 == 5.0 && r.w1 == "u0" && r.c1 == "rate_limit"));
  r = run(sc, 50.0, idle());
  CHECK(r.u1 == 10.0);
  for (int i = 0; i < 7; ++i) r = run(sc, 50.0, idle());
  CHECK((r.u1 == 45.0 && r.w1 == "u0" && r.c1 == "rate_limit"));
  r = run(sc, 50.0, idle());
  CHECK((r.u1 == 50.0 && r.w1 == "u0" && r.c1.empty()));  // a move of exactly 5: not suppressed
  r = run(sc, 50.0, with(idle(), {{"tc_0", 47.0}}));
  CHECK((r.u1 == 47.0 && r.w1 == "tc_0" && r.c1.empty()));  // a 3 % move passes
  r = run(sc, 50.0, with(idle(), {{"tc_0", 10.0}}));
  CHECK((r.u1 == 42.0 && r.w1 == "tc_0" && r.c1 == "rate_limit"));
  // Both conditioning stages act: the last one that changed the value is reported.
  r = run(sc, 50.0, with(idle(), {{"cc_3000", 150.0}}));
  CHECK((r.u1 == 47.0 && r.w1 == "cc_3000" && r.c1 == "rate_limit"));
  CHECK(sc.record()["u1"].back() == "rate_limit");
  // u2 has no rate_limit stage.
  CHECK(r.u2 == 30.0);
  CHECK(r.c2.empty());
}

TEST_CASE("selector_chain: parameter errors") {
  CHECK(error_of(paper_chain()).first == "<no error>");
  auto edit = [](auto f) {
    json p = paper_chain();
    f(p["mvs"]);
    return error_of(p);
  };

  auto e = edit([](json& m) { m["u1"][2]["max"][1] = "tc_7"; });
  CHECK(e.first == "mvs.u1.2.max.1");
  CHECK(e.second ==
        "unknown agent 'tc_7'; expected one of tc_heater, cc_1000, tc_5, tc_20, tc_0, cc_3000");

  e = edit([](json& m) { m["u1"][3]["min"][0] = "tc_heater"; });
  CHECK(e.first == "mvs.u1.3.min.0");
  CHECK(e.second == "agent 'tc_heater' drives u2, not u1");

  e = edit([](json& m) { m["u2"][0]["direct"] = "tc_5"; });
  CHECK(e.first == "mvs.u2.0.direct");
  CHECK(e.second == "agent 'tc_5' drives u1, not u2");

  e = edit([](json& m) { m["u1"][0]["init"] = "u_zero"; });
  CHECK(e.first == "mvs.u1.0.init");
  CHECK(e.second == "unknown signal 'u_zero'; expected one of C, T, u0");

  e = edit([](json& m) { m.erase("u2"); });
  CHECK(e.first == "mvs");
  CHECK(e.second == "no network for MV 'u2'");

  e = edit([](json& m) { m["u3"] = m["u2"]; });
  CHECK(e.first == "mvs.u3");

  e = edit([](json& m) { m["u1"].erase(0); });
  CHECK(e.first == "mvs.u1.0.min");

  e = edit([](json& m) { m["u1"][3] = {{"init", "u0"}}; });
  CHECK(e.first == "mvs.u1.3.init");

  e = edit([](json& m) { m["u1"][5]["clip"] = {100, 0}; });
  CHECK(e.first == "mvs.u1.5.clip");

  e = edit([](json& m) { m["u1"][1]["max"] = {"tc_5"}; });
  CHECK(e.first == "mvs.u1.1");  // two kinds in one stage

  e = edit([](json& m) { m["u1"][4] = {{"rate_limit", -5}}; });
  CHECK(e.first == "mvs.u1.4.rate_limit");
  CHECK(e.second == "rate must be > 0 [%/min]");

  e = edit([](json& m) { m["u1"][2]["max"] = json::array(); });
  CHECK(e.first == "mvs.u1.2.max");

  CHECK(error_of(json::object()).first == "mvs");
}

TEST_CASE("selector_chain: through the C ABI") {
  const arcmas_plugin_descriptor* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_ORCHESTRATOR);
  CHECK(std::string(d->name) == "selector_chain");
  CHECK(json::parse(d->param_schema)["additionalProperties"] == false);
  arcmas_host host{sizeof(arcmas_host), nullptr, nullptr, nullptr, nullptr, nullptr};
  const std::string params = paper_chain().dump(), ctx = context_json().dump();
  arcmas_instance h = d->create(&host, params.c_str(), ctx.c_str());
  REQUIRE(h != nullptr);
  auto* vt = static_cast<const arcmas_orchestrator_vtable*>(d->vtable);
  CHECK(json::parse(vt->describe(h))["elements"].size() == 8);
  double proposals[] = {30, 10, 80, 20, 90, 0}, signals[] = {0, 0, 50}, mv[2];
  int32_t winner[2];
  arcmas_arbitration_input in{0, proposals, 6, signals, 3};
  arcmas_arbitration_output out{mv, winner, 2};
  CHECK(vt->arbitrate(h, &in, &out) == ARCMAS_OK);
  CHECK((mv[0] == 50.0 && winner[0] == 0 && mv[1] == 30.0 && winner[1] == 6));
  // The optional conditioned() reports the stages of that arbitration.
  REQUIRE(d->vtable_size >= offsetof(arcmas_orchestrator_vtable, conditioned) + sizeof vt->conditioned);
  REQUIRE(vt->conditioned != nullptr);
  // Nothing is tunable: the SDK leaves both optional slots NULL.
  REQUIRE(d->vtable_size >= offsetof(arcmas_orchestrator_vtable, set_tunables) + sizeof vt->set_tunables);
  CHECK(vt->tunables == nullptr);
  CHECK(vt->set_tunables == nullptr);
  int32_t stage[2] = {7, 7};
  CHECK(vt->conditioned(h, stage, 2) == ARCMAS_OK);
  CHECK((stage[0] == -1 && stage[1] == -1));
  proposals[0] = 130.0;  // the heater asks for more than 100 %
  CHECK(vt->arbitrate(h, &in, &out) == ARCMAS_OK);
  CHECK(vt->conditioned(h, stage, 2) == ARCMAS_OK);
  CHECK((mv[1] == 100.0 && winner[1] == 6 && stage[0] == -1 && stage[1] == 7));
  proposals[0] = 30.0;
  in.n_proposals = 5;
  CHECK(vt->arbitrate(h, &in, &out) == ARCMAS_ERROR);
  CHECK(std::string(d->last_error(h)).find("expected 6 proposals") != std::string::npos);
  d->destroy(h);
}
