// Plugins written in the test itself, served from memory rather than from a
// shared object, and the parts of a run built from them by hand: what a tier
// test needs to drive a tier without a scenario, an architecture or any
// shipped plugin. Each fake does one plain thing, so that a test can say
// what the tier must make of it:
//  - LinearOperator proposes gain * signals[signal] + bias, with a mode
//    number when it is given one, and keeps every value it was told was
//    applied;
//  - LowestOrchestrator sets each MV to the lowest proposal of the agents on
//    it (the winner is that agent), plus a tunable offset in [-10, 10];
//  - ScriptedSupervisor answers the k-th tick with the k-th text of its
//    list (the last one again past its end) and keeps every snapshot.
#pragma once

#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/plugin.hpp"
#include "config/document.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"
#include "sim/agent_slot.hpp"

namespace arcmas::test {

/** Plugin class @p T as the loader would hand it over, without a file. */
template <class T>
LoadedPlugin in_memory_plugin(const char* name) {
  static const arcmas_plugin_descriptor descriptor = sdk::detail::make_descriptor<T>(name, "0.0.0", nullptr);
  return LoadedPlugin{std::filesystem::path("in-memory") / name, &descriptor};
}

class LinearOperator final : public sdk::Operator {
 public:
  LinearOperator(const sdk::Params& p, const sdk::Context&, sdk::Host&)
      : signal_(static_cast<std::size_t>(p.integer("signal", 0))),
        gain_(p.number("gain", 1.0)),
        bias_(p.number("bias", 0.0)),
        mode_(static_cast<int32_t>(p.integer("mode", -1))) {}
  sdk::Proposal propose(const sdk::Observation& obs) override {
    const double y = signal_ < obs.n_signals ? obs.signals[signal_] : std::numeric_limits<double>::quiet_NaN();
    return {gain_ * y + bias_, mode_, nullptr};
  }
  void applied(SimTime t, double u) override { told().push_back({to_seconds(t), u}); }
  /** Every (t, u) any LinearOperator was told, in order: the test clears it. */
  static std::vector<std::pair<double, double>>& told() {
    static std::vector<std::pair<double, double>> v;
    return v;
  }

 private:
  std::size_t signal_;
  double gain_, bias_;
  int32_t mode_;
};

class LowestOrchestrator final : public sdk::Orchestrator {
 public:
  LowestOrchestrator(const sdk::Params&, const sdk::Context& c, sdk::Host&) : mvs_(c.mvs()) {
    for (const auto& a : c.agents()) {
      names_.push_back(a.name);
      for (std::size_t m = 0; m < mvs_.size(); ++m)
        if (mvs_[m] == a.mv) on_mv_.push_back(m);
    }
  }
  nlohmann::json describe() const override { return {{"elements", names_}}; }
  void arbitrate(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override {
    for (std::size_t m = 0; m < out.n_mv; ++m) {
      int32_t best = -1;
      for (std::size_t i = 0; i < in.n_proposals; ++i)
        if (on_mv_[i] == m && (best < 0 || in.proposals[i] < in.proposals[static_cast<std::size_t>(best)]))
          best = static_cast<int32_t>(i);
      if (best >= 0) out.mv[m] = in.proposals[static_cast<std::size_t>(best)] + offset_;
      out.winner[m] = best;
    }
  }
  nlohmann::json tunables() const override {
    return {{"tunables",
             {{{"name", "offset"},
               {"unit", ""},
               {"min", -10.0},
               {"max", 10.0},
               {"value", offset_},
               {"description", "added to every MV"}}}}};
  }
  void set_tunables(const nlohmann::json& update) override {
    for (const auto& [name, value] : update.items()) {
      if (name != "offset") throw sdk::TunableError("no tunable '" + name + "'");
      if (!value.is_number() || value.get<double>() < -10.0 || value.get<double>() > 10.0)
        throw sdk::TunableError("offset outside [-10, 10]");
    }
    if (update.contains("offset")) offset_ = update.at("offset").get<double>();
  }

 private:
  std::vector<std::string> mvs_, names_;
  std::vector<std::size_t> on_mv_;  // per agent
  double offset_{0.0};
};

class ScriptedSupervisor final : public sdk::Supervisor {
 public:
  ScriptedSupervisor(const sdk::Params& p, const sdk::Context&, sdk::Host&) : answers_(p.strings("answers")) {}
  nlohmann::json tick(SimTime, const nlohmann::json& snapshot) override {
    seen().push_back(snapshot);
    const std::string& text = answers_[std::min(k_++, answers_.size() - 1)];
    return nlohmann::json::parse(text, nullptr, false).is_discarded() ? nlohmann::json(text)
                                                                      : nlohmann::json::parse(text);
  }
  /** Every snapshot any ScriptedSupervisor was given, in order: the test clears it. */
  static std::vector<nlohmann::json>& seen() {
    static std::vector<nlohmann::json> v;
    return v;
  }

 private:
  std::vector<std::string> answers_;
  std::size_t k_{0};
};

/** The world the hand-built parts share, as the host's contexts give it
 *  (schemas/context.schema.json): signals C and T, MVs u1 and u2 (0 to 100
 *  %), agents a on u1 and b, c on u2. */
inline nlohmann::json world_context(const std::string& name, double period_s) {
  return {{"name", name},
          {"seed", 1},
          {"sample_period_s", 2.0},
          {"period_s", period_s},
          {"signals", {"C", "T"}},
          {"signal_info", {{"C", {{"unit", "ppm"}, {"format", ".0f"}}}, {"T", {{"unit", "degC"}, {"format", ".1f"}}}}},
          {"mv_info",
           {{"u1", {{"unit", "%"}, {"format", ".1f"}, {"min", 0.0}, {"max", 100.0}}},
            {"u2", {{"unit", "%"}, {"format", ".1f"}, {"min", 0.0}, {"max", 100.0}}}}}};
}

inline nlohmann::json world_agents() {
  return {{{"name", "a"}, {"mv", "u1"}}, {{"name", "b"}, {"mv", "u2"}}, {{"name", "c"}, {"mv", "u2"}}};
}

/** An operator's context in that world. */
inline nlohmann::json operator_context(const std::string& name, const std::string& mv) {
  auto c = world_context(name, 2.0);
  c["mv"] = mv;
  c["initial_u"] = 0.0;
  return c;
}

/** The orchestrator's context in that world. */
inline nlohmann::json arbiter_context(const std::string& name) {
  auto c = world_context(name, 4.0);
  c["cvs"] = {"C", "T"};
  c["mvs"] = {"u1", "u2"};
  c["agents"] = world_agents();
  c["initial_mv"] = {{"u1", 50.0}, {"u2", 0.0}};
  return c;
}

/** The supervisor's context in that world, @p arbiter's tunables at the start. */
inline nlohmann::json supervisor_context(const std::string& name, const ArbiterInstance& arbiter) {
  auto c = world_context(name, 60.0);
  c["rate_window_s"] = 20.0;
  c["cvs"] = {"C", "T"};
  c["mvs"] = {"u1", "u2"};
  nlohmann::json agents = world_agents();
  for (auto& a : agents) a.update({{"cv", nullptr}, {"selector", nullptr}, {"priority", nullptr}});
  c["agents"] = agents;
  c["tunables"] = arbiter.tunables().at("tunables");
  c["network"] = nlohmann::json::object();
  c["llm_backends"] = nlohmann::json::array();
  return c;
}

/** A YAML document holding params for the fakes, at /<name>/params. */
inline Document params_document(const std::string& yaml) { return load_yaml_text(yaml, "hand-built.yaml"); }

/** An agent slot for a LinearOperator whose params sit at /<name>/params in
 *  @p doc, on MV number @p mv (named @p mv_name). */
inline AgentSlot linear_agent(const Document& doc, const std::string& name, std::size_t mv, const std::string& mv_name) {
  AgentSlot a;
  a.config.name = name;
  a.config.mv = mv_name;
  a.mv = mv;
  a.instance = std::make_unique<OperatorInstance>(in_memory_plugin<LinearOperator>("linear_operator"), doc,
                                                  "/" + name + "/params", operator_context(name, mv_name));
  return a;
}

}  // namespace arcmas::test
