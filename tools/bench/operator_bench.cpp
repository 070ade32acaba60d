// arcmas_operator_bench: the cost of one operator poll, a rule agent in C++
// against the same law written in Python (the python operator running
// examples/python_agents/rule_agent.py).
//
//   arcmas_operator_bench [--polls N] [--repeats R]
//
// Both plugins are loaded and called as a run calls them (the engine's
// loader and instance wrappers, propose then applied then record at every
// poll), on the same walk of the CV through the band. The Python
// interpreter's start-up is timed apart: it is the first python agent's
// creation less a second one's. Prints the median microseconds per poll of
// each, their difference and their ratio.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "config/document.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"

namespace {

using clock_type = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

nlohmann::json agent_params(bool python) {
  nlohmann::json p = {{"cv", "T"}, {"sp", 5.0}, {"constraint", "lower"}, {"u_idle", 100.0}, {"u_saturate", 0.0},
                      {"pb", 1.0}, {"rate_max", 10.0}};
  if (python) {
    p["module"] = "rule_agent";
    p["class"] = "RuleAgent";
    p["path"] = ARCMAS_SOURCE_DIR "/examples/python_agents";
  }
  return p;
}

nlohmann::json agent_context(const std::string& name) {
  return {{"name", name},
          {"mv", "u1"},
          {"signals", {"T"}},
          {"signal_info", {{"T", {{"unit", "degC"}, {"format", ".2f"}}}}},
          {"mv_info", {{"u1", {{"unit", "%"}, {"format", ".1f"}, {"min", 0.0}, {"max", 100.0}}}}},
          {"period_s", 60.0},
          {"sample_period_s", 2.0},
          {"initial_u", 50.0},
          {"seed", 1},
          {"prompts", nlohmann::json::object()},
          {"dir", ARCMAS_SOURCE_DIR}};
}

std::unique_ptr<arcmas::OperatorInstance> make(const arcmas::LoadedPlugin& plugin, bool python, const std::string& name) {
  arcmas::Document doc;
  doc.json = {{"params", agent_params(python)}};
  return std::make_unique<arcmas::OperatorInstance>(plugin, doc, "/params", agent_context(name));
}

/** Seconds per poll over @p polls polls of a slow walk through the band. */
double time_polls(const arcmas::OperatorInstance& agent, int polls) {
  double signal = 0.0;
  double sink = 0.0;
  const auto t0 = clock_type::now();
  for (int k = 0; k < polls; ++k) {
    signal = 5.0 + 1.5 * std::sin(0.01 * k);
    const arcmas_observation obs{static_cast<int64_t>(k) * 60'000'000, &signal, 1};
    const arcmas_proposal p = agent.propose(obs);
    agent.applied(obs.t_us, p.u);
    sink += static_cast<double>(agent.record().size()) + p.u;
  }
  const double s = seconds_since(t0);
  if (sink < 0) fmt::print("");  // keeps the loop's results alive
  return s / polls;
}

}  // namespace

int main(int argc, char** argv) {
  int polls = 20000, repeats = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--polls" && i + 1 < argc) {
      polls = std::max(1, std::stoi(argv[++i]));
    } else if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::stoi(argv[++i]));
    } else {
      fmt::print(a == "--help" || a == "-h" ? stdout : stderr,
                 "usage: arcmas_operator_bench [--polls N] [--repeats R]\n"
                 "Times one poll (propose, applied, record) of a C++ rule agent and of the same law\n"
                 "as a Python agent (the python operator), median of R repeats of N polls each.\n");
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  try {
    arcmas::PluginLoader loader;
    const auto& rule = loader.load("rule", ARCMAS_KIND_OPERATOR);
    const auto& python = loader.load("python", ARCMAS_KIND_OPERATOR);

    auto t0 = clock_type::now();
    auto first = make(python, true, "py_first");
    const double first_create_s = seconds_since(t0);
    t0 = clock_type::now();
    auto py = make(python, true, "py_agent");
    const double second_create_s = seconds_since(t0);
    auto cc = make(rule, false, "rule_agent");

    std::vector<double> rule_s, python_s;
    for (int r = 0; r < repeats; ++r) {
      // Fresh agents each repeat, so every repeat walks the same polls.
      cc = make(rule, false, "rule_agent");
      py = make(python, true, "py_agent");
      rule_s.push_back(time_polls(*cc, polls));
      python_s.push_back(time_polls(*py, polls));
    }
    const double rule_us = 1e6 * median(rule_s), python_us = 1e6 * median(python_s);
    fmt::print("polls per repeat {}, median of {} repeats\n", polls, repeats);
    fmt::print("interpreter start-up (first python agent's creation less a second's): {:.1f} ms\n",
               1e3 * (first_create_s - second_create_s));
    fmt::print("  first python agent created in {:.1f} ms, a second in {:.2f} ms\n", 1e3 * first_create_s,
               1e3 * second_create_s);
    fmt::print("{:<28} {:>10}\n", "agent", "us/poll");
    fmt::print("{:<28} {:>10.3f}\n", "rule (C++)", rule_us);
    fmt::print("{:<28} {:>10.3f}\n", "python (rule_agent.py)", python_us);
    fmt::print("python - rule: {:.3f} us per poll (budget 50); python / rule: {:.1f}x\n", python_us - rule_us,
               python_us / rule_us);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
