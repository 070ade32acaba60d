// The fixture of smart_chain's tests: the paper's chain under smart_chain,
// with setpoints as signals and a 2 s period.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "smart_chain.hpp"

namespace smart_test {

using nlohmann::json;
namespace sdk = arcmas::sdk;
using arcmas::plugins::SmartChain;

// Agents deliberately declared in another order than the network lists them.
inline const std::vector<std::pair<std::string, std::string>> kAgents{
    {"tc_heater", "u2"}, {"cc_1000", "u1"}, {"tc_5", "u1"}, {"tc_20", "u1"}, {"tc_0", "u1"}, {"cc_3000", "u1"}};

// Signal order of the fixture's observation.
enum Signal { kC,
              kT,
              kU0,
              kSpTc5,
              kSpCc1000,
              kSpTc20,
              kSpTc0,
              kSpCc3000,
              kNSignals };

inline json context_json() {
  json agents = json::array();
  for (const auto& [n, mv] : kAgents) agents.push_back({{"name", n}, {"mv", mv}});
  return {{"name", "smart_chain"},
          {"signals", {"C", "T", "u0", "sp_tc_5", "sp_cc_1000", "sp_tc_20", "sp_tc_0", "sp_cc_3000"}},
          {"period_s", 2.0},
          {"sample_period_s", 2.0},
          {"agents", agents},
          {"mvs", {"u1", "u2"}},
          {"initial_mv", {{"u1", 0.0}, {"u2", 0.0}}}};
}

inline json paper_network() {
  return {{"u1",
           {{{"init", "u0"}},
            {{"min", {"tc_5"}}},
            {{"max", {"cc_1000", "tc_20"}}},
            {{"min", {"tc_0"}}},
            {{"max", {"cc_3000"}}},
            {{"clip", {0, 100}}}}},
          {"u2", {{{"direct", "tc_heater"}}, {{"clip", {0, 100}}}}}};
}

// Window 60 s (30 intervals of 2 s), full scale 100, bias at most 25,
// takeover margin 10.
inline json smart_params(double dwell = 0.0, double k_T = 0.0, double k_C = 0.0, double hold_band = 0.0) {
  return {{"mvs", paper_network()},
          {"dwell", dwell},
          {"hold_band", hold_band},
          {"takeover_margin", 10},
          {"trend",
           {{"window", "60 s"},
            {"full_scale", 100},
            {"max_bias", 25},
            {"gains", {{"T", {{"name", "k_trend_T"}, {"value", k_T}}}, {"C", {{"name", "k_trend_C"}, {"value", k_C}}}}},
            {"agents",
             {{"tc_5", {{"cv", "T"}, {"side", "lower"}, {"setpoint", "sp_tc_5"}, {"band", 1}}},
              {"cc_1000", {{"cv", "C"}, {"side", "upper"}, {"setpoint", "sp_cc_1000"}, {"band", 100}}},
              {"tc_20", {{"cv", "T"}, {"side", "upper"}, {"setpoint", "sp_tc_20"}, {"band", 1}}},
              {"tc_0", {{"cv", "T"}, {"side", "lower"}, {"setpoint", "sp_tc_0"}, {"band", 1}}},
              {"cc_3000", {{"cv", "C"}, {"side", "upper"}, {"setpoint", 3000}, {"band", 300}}}}}}},
          {"guards", {{{"signal", "T"}, {"below", 3}, {"mv", "u1"}, {"forbid", "raise"}}}}};
}

inline SmartChain make(const json& params) {
  static sdk::Host host(nullptr);
  return SmartChain(sdk::Params(params), sdk::Context(context_json()), host);
}

inline std::vector<double> signals(double C, double T, double u0 = 50.0) {
  std::vector<double> s(kNSignals);
  s[kC] = C, s[kT] = T, s[kU0] = u0;
  s[kSpTc5] = 5, s[kSpCc1000] = 1000, s[kSpTc20] = 20, s[kSpTc0] = 0, s[kSpCc3000] = 3000;
  return s;
}

inline std::size_t agent_index(const std::string& name) {
  for (std::size_t i = 0; i < kAgents.size(); ++i)
    if (kAgents[i].first == name) return i;
  throw std::runtime_error("no agent " + name);
}

struct Result {
  double u1, u2;
  std::string w1, w2;
};

// One arbitration at @p t_s with proposals by agent name.
inline Result step(SmartChain& sc, double t_s, const std::map<std::string, double>& p,
                   const std::vector<double>& sig) {
  std::vector<double> proposals;
  for (const auto& [n, mv] : kAgents) proposals.push_back(p.at(n));
  double mv[2];
  int32_t winner[2];
  int32_t conditioned[2] = {-1, -1};
  sdk::ArbitrationInput in{arcmas::seconds_to_simtime(t_s), proposals.data(), proposals.size(), sig.data(),
                           sig.size()};
  sdk::ArbitrationOutput out{mv, winner, 2, conditioned};
  sc.arbitrate(in, out);
  return {mv[0], mv[1], sc.elements().at(winner[0]), sc.elements().at(winner[1])};
}

// A baseline where u0 (50) wins u1 and the heater wins u2.
inline std::map<std::string, double> idle() {
  return {{"tc_5", 80.0}, {"cc_1000", 10.0}, {"tc_20", 20.0}, {"tc_0", 90.0}, {"cc_3000", 0.0}, {"tc_heater", 30.0}};
}

inline std::map<std::string, double> with(std::map<std::string, double> p,
                                          const std::map<std::string, double>& changes) {
  for (const auto& [k, v] : changes) p[k] = v;
  return p;
}

}  // namespace smart_test
