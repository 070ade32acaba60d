// What a faithful model would answer, read out of the rendered prompt as the
// scenario's state template words it: the recommended mode with the rule's
// intensity in whole percent. Used by the loopback test server (a stand-in)
// in the tests; like a real server it sees only what the HTTP backends
// send, the text.
#pragma once

#include <regex>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas::test {

inline std::string faithful_answer(const nlohmann::json& request) {
  std::string state;
  for (const auto& m : request.at("messages"))
    if (m.value("role", "") == "user") state = m.value("content", "");
  std::smatch mode, pct;
  std::regex_search(state, mode, std::regex(R"(recommended mode \(from rule\)\s*:\s*(IDLE|ACTIVE|SATURATED))"));
  std::regex_search(state, pct, std::regex(R"(linear alpha = [0-9.]+, intensity ([0-9]+)\))"));
  nlohmann::json a = {{"mode", mode.size() > 1 ? mode[1].str() : "IDLE"},
                      {"intensity", pct.size() > 1 ? std::stoi(pct[1].str()) : 0},
                      {"rationale", "test stand-in: following the recommended mode"}};
  return a.dump();
}

}  // namespace arcmas::test
