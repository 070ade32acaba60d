// The regime rules (sdk/regime_rules.hpp) and the scheduled supervisor
// through their C++ interfaces: classification, the table, located errors.
#include <catch2/catch.hpp>

#include "scheduled.hpp"

using arcmas::sdk::ParamError;
using arcmas::sdk::RegimeRules;
using nlohmann::json;

namespace {

const json kSpec = json::parse(R"({
  "regimes": ["calm", "hot", "busy"],
  "rules": [
    {"regime": "hot", "when": {"all": [{"cv": "X", "above": 10, "rate_above": 0}, {"mv": "m", "above": 90}]}},
    {"regime": "busy", "when": {"any": [{"mv": "m", "switches_at_least": 3},
                                        {"some_agent": {"cv": "X", "mode": "ACTIVE"}}]}}
  ],
  "otherwise": "calm",
  "table": {"calm": {"a": 1, "b": 0}, "hot": {"a": 5, "b": 2}, "busy": {"a": 9, "b": 1}}
})");
const std::vector<RegimeRules::Bound> kBounds = {{"a", 1, 9}, {"b", 0, 2}};

json snapshot(double x, double rate, double m, int switches, const std::string& mode) {
  return {{"cvs", {{"X", {{"unit", "u"}, {"value", x}, {"rate_per_min", rate}}}}},
          {"mvs", {{"m", {{"value", m}, {"winner", "p"}, {"stage", 1}, {"selector", "min"}, {"winner_switches", switches}}}}},
          {"agents", json::array({{{"name", "p"}, {"cv", "X"}, {"mv", "m"}, {"mode", mode}}})}};
}

std::string error_key(const json& spec) {
  try {
    RegimeRules::parse(spec, "classification", {"X"}, {"m"}, kBounds);
  } catch (const ParamError& e) {
    return e.key();
  }
  return "<no error>";
}

}  // namespace

TEST_CASE("regime rules: the first rule that holds wins, else otherwise") {
  const auto r = RegimeRules::parse(kSpec, "classification", {"X"}, {"m"}, kBounds);
  CHECK(r.classify(snapshot(11, 0.5, 95, 5, "ACTIVE")).regime == "hot");  // both hold: the first
  CHECK(r.classify(snapshot(11, -0.5, 95, 0, "IDLE")).regime == "calm");  // falling: not hot
  CHECK(r.classify(snapshot(5, 0, 10, 3, "IDLE")).regime == "busy");
  CHECK(r.classify(snapshot(5, 0, 10, 0, "ACTIVE")).regime == "busy");
  const auto calm = r.classify(snapshot(5, 0, 10, 2, "IDLE"));
  CHECK(calm.regime == "calm");
  CHECK(calm.rule == -1);
  const auto hot = r.classify(snapshot(12, 0.25, 95, 0, "IDLE"));
  CHECK(hot.rule == 0);
  CHECK(hot.why == "rule 1 (hot): X 12 > 10, X rate 0.25 > 0 and m 95 > 90");
  CHECK(r.parameters("hot") == json{{"a", 5}, {"b", 2}});
  // A stand-in reading the same specification from a request agrees.
  const auto again = RegimeRules::from_json(kSpec);
  for (double x : {5.0, 11.0})
    for (double rate : {-1.0, 1.0})
      for (int sw : {0, 4}) {
        const auto s = snapshot(x, rate, 95, sw, "IDLE");
        CHECK(again.classify(s).regime == r.classify(s).regime);
      }
}

TEST_CASE("regime rules: every mistake is reported at its key") {
  CHECK(error_key(kSpec) == "<no error>");
  auto bad = kSpec;
  bad["table"]["hot"]["a"] = 10;  // above the tunable's max
  CHECK(error_key(bad) == "classification.table.hot.a");
  bad = kSpec;
  bad["table"]["hot"]["c"] = 1;
  CHECK(error_key(bad) == "classification.table.hot.c");
  bad = kSpec;
  bad["table"]["calm"].erase("b");
  CHECK(error_key(bad) == "classification.table.calm");
  bad = kSpec;
  bad["table"].erase("busy");
  CHECK(error_key(bad) == "classification.table");
  bad = kSpec;
  bad["rules"][0]["regime"] = "warm";
  CHECK(error_key(bad) == "classification.rules.0.regime");
  bad = kSpec;
  bad["rules"][0]["when"]["all"][0]["cv"] = "Y";
  CHECK(error_key(bad) == "classification.rules.0.when.all.0.cv");
  bad = kSpec;
  bad["rules"][0]["when"]["all"][1]["beyond"] = 3;
  CHECK(error_key(bad) == "classification.rules.0.when.all.1.beyond");
  bad = kSpec;
  bad["rules"][1]["when"]["any"][1]["some_agent"]["colour"] = "red";
  CHECK(error_key(bad) == "classification.rules.1.when.any.1.some_agent.colour");
  bad = kSpec;
  bad["otherwise"] = "none";
  CHECK(error_key(bad) == "classification.otherwise");
  bad = kSpec;
  bad["regimes"].push_back("calm");
  CHECK(error_key(bad) == "classification.regimes.3");
}
