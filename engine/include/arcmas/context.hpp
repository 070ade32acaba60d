/**
 * @file context.hpp
 * @brief Typed access to what the host tells a plugin about its place in
 *        the run (the context JSON handed to create()).
 *
 * The keys each kind receives are specified in schemas/context.schema.json.
 * Every accessor reads a key the host must have sent: a missing or
 * mistyped key is an error (std::runtime_error naming the key), never a
 * silent default. Which accessors a kind may use:
 *   every kind:                     name(), seed()
 *   plant, operator, orchestrator,
 *   controller:                     sample_period_s()
 *   operator, orchestrator,
 *   controller, supervisor:         signal_info(), mv_info()
 *   operator:                       signals(), signal_index(), period_s(), mv(), initial_u(),
 *                                   records_kept()
 *   orchestrator, controller:       signals(), cvs(), signal_index(), period_s(), agents(), mvs(),
 *                                   initial_mv()
 *   supervisor:                     signals(), cvs(), period_s(), agents(), roles(), mvs(), tunables(),
 *                                   network(), rate_window_s(), llm_backends()
 *   every kind:                     plant_known()
 */
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/params.hpp"

namespace arcmas::sdk {

class Context {
 public:
  /** An agent as an orchestrator or controller sees it. */
  struct Agent {
    std::string name;
    std::string mv;
  };

  /** A parameter of the orchestrator a supervisor may change. */
  struct Tunable {
    std::string name, unit, description;
    double min{0}, max{0}, value{0};  ///< updates lie in [min, max]; value is the one in force
  };
  /** An agent as a supervisor sees it: its identity and its place in the
   *  orchestrator's network (empty when the agent or the orchestrator does
   *  not say). */
  struct Role {
    std::string name, mv, cv, selector;  ///< cv, selector: "" when unknown
    int priority{-1};                    ///< the stage index in its MV's network; -1 when unknown
  };

  /** A signal as the plant describes it. */
  struct SignalInfo {
    std::string unit;    ///< "" when the plant gives none
    std::string format;  ///< the {fmt} spec prompts print it with, e.g. ".1f" (default ".4g")
  };
  /** A plant input (an MV) as the plant describes it. */
  struct MvInfo {
    std::string unit;
    std::string format;
    double min{0.0}, max{100.0};  ///< the range it moves over, in its unit; min < max
    double span() const { return max - min; }
  };

  explicit Context(nlohmann::json doc) : doc_(std::move(doc)) {
    if (doc_.is_object() && doc_.contains("signals")) signals_ = get<std::vector<std::string>>("signals");
  }

  /** False when the host creates the plugin only to check an architecture
   *  file alone (`arcmas validate ARCH.yaml`), with no plant: then any
   *  signal name is accepted (signal_index() numbers the names as they are
   *  asked for), signal_info() gives the default format, mv_info() an
   *  unbounded range, initial_mv() 0, mvs() the MVs the agents drive, and
   *  the periods are the architecture's own (1 s where it says sample or
   *  operator). A plugin skips the checks that need the plant's names
   *  when this is false; every other check of its create() is made as in
   *  a run, so that validate reports what run would. */
  bool plant_known() const { return !(doc_.is_object() && doc_.value("plant_unknown", false)); }

  /** The instance name from YAML (an agent's name, a backend's name, or the plugin name). */
  std::string name() const { return get<std::string>("name"); }
  /** The run's seed. */
  std::uint64_t seed() const { return get<std::uint64_t>("seed"); }
  /** The regulatory sample period [s]. */
  double sample_period_s() const { return get<double>("sample_period_s"); }
  /** How often the plugin is called [s]: an agent's poll period, an arbiter's period. */
  double period_s() const { return get<double>("period_s"); }

  /** Names of the signals an observation carries, in order. */
  const std::vector<std::string>& signals() const {
    require("signals");
    return signals_;
  }
  /** Index of a signal, or ParamError on @p key if there is none. */
  std::size_t signal_index(const std::string& signal, const std::string& key) const {
    const auto& names = signals();
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == signal) return i;
    if (!plant_known()) {
      signals_.push_back(signal);
      return signals_.size() - 1;
    }
    std::string known;
    for (const auto& s : names) known += (known.empty() ? "" : ", ") + s;
    throw ParamError(key, "unknown signal '" + signal + "'; expected one of " + known);
  }

  /** Unit and prompt format of an observed signal (a name of signals()). */
  SignalInfo signal_info(const std::string& signal) const {
    if (!plant_known()) return SignalInfo{"", ".4g"};
    const auto& all = require("signal_info");
    const auto it = all.find(signal);
    if (it == all.end() || !it->is_object())
      throw std::runtime_error("the host's context has no signal_info." + signal);
    return SignalInfo{it->value("unit", std::string{}), it->value("format", std::string{".4g"})};
  }
  /** Unit, prompt format and range of a plant input. */
  MvInfo mv_info(const std::string& mv) const {
    if (!plant_known())
      return MvInfo{"", ".4g", -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    const auto& all = require("mv_info");
    const auto it = all.find(mv);
    if (it == all.end() || !it->is_object() || !it->contains("min") || !it->contains("max"))
      throw std::runtime_error("the host's context has no mv_info." + mv + " with min and max");
    MvInfo m;
    m.unit = it->value("unit", std::string{});
    m.format = it->value("format", std::string{".4g"});
    m.min = it->at("min").get<double>();
    m.max = it->at("max").get<double>();
    return m;
  }

  /** An operator's MV (a plant input name). */
  std::string mv() const { return get<std::string>("mv"); }
  /** The value applied to an operator's MV at the start. */
  double initial_u() const { return get<double>("initial_u"); }
  /** Whether the host keeps an operator's per-poll record (record() is
   *  read after its polls): false for a run with metrics-only outputs. An
   *  agent that reads a reply's request_hash only for its record may then
   *  pass ARCMAS_LLM_CALL_HASH_UNREAD. True when the host does not say. */
  bool records_kept() const {
    if (!doc_.is_object() || !doc_.contains("records")) return true;
    return get<bool>("records");  // mistyped: an error naming the key
  }

  /** The agents of the architecture, in declaration order. */
  std::vector<Agent> agents() const {
    std::vector<Agent> out;
    for (const auto& a : require("agents"))
      out.push_back(Agent{a.at("name").get<std::string>(), a.at("mv").get<std::string>()});
    return out;
  }
  /** The plant's inputs, in the order of the arbitration output. */
  std::vector<std::string> mvs() const { return get<std::vector<std::string>>("mvs"); }
  /** The value applied to MV @p mv at the start. */
  double initial_mv(const std::string& mv) const {
    if (!plant_known()) return 0.0;
    const auto& init = require("initial_mv");
    if (!init.is_object() || !init.contains(mv) || !init.at(mv).is_number())
      throw std::runtime_error("the host's context has no number initial_mv." + mv);
    return init.at(mv).get<double>();
  }

  /** A supervisor's view of the agents, in declaration order. */
  std::vector<Role> roles() const {
    std::vector<Role> out;
    for (const auto& a : require("agents")) {
      Role r;
      r.name = a.at("name").get<std::string>();
      r.mv = a.at("mv").get<std::string>();
      if (a.contains("cv") && a.at("cv").is_string()) r.cv = a.at("cv").get<std::string>();
      if (a.contains("selector") && a.at("selector").is_string()) r.selector = a.at("selector").get<std::string>();
      if (a.contains("priority") && a.at("priority").is_number_integer()) r.priority = a.at("priority").get<int>();
      out.push_back(std::move(r));
    }
    return out;
  }
  /** The orchestrator's tunables, with the values in force at the start. */
  std::vector<Tunable> tunables() const {
    std::vector<Tunable> out;
    for (const auto& t : require("tunables")) {
      Tunable x;
      x.name = t.at("name").get<std::string>();
      x.unit = t.value("unit", std::string{});
      x.description = t.value("description", std::string{});
      x.min = t.at("min").get<double>();
      x.max = t.at("max").get<double>();
      x.value = t.at("value").get<double>();
      out.push_back(std::move(x));
    }
    return out;
  }
  /** The orchestrator's network as its describe() gives it
   *  ({"<mv>": [{"stage","selector","members"}]}); {} when it gives none. */
  const nlohmann::json& network() const { return require("network"); }
  /** The measured plant states: the CVs of a supervisor's snapshot. */
  std::vector<std::string> cvs() const { return get<std::vector<std::string>>("cvs"); }
  /** The window of the CV rates in a supervisor's snapshot [s]. */
  double rate_window_s() const { return get<double>("rate_window_s"); }
  /** The names of the LLM backends the architecture declares. */
  std::vector<std::string> llm_backends() const { return get<std::vector<std::string>>("llm_backends"); }

  bool has(const std::string& key) const { return doc_.is_object() && doc_.contains(key); }
  const nlohmann::json& raw() const { return doc_; }

 private:
  const nlohmann::json& require(const std::string& key) const {
    if (!has(key))
      throw std::runtime_error("the host's context has no '" + key + "' (see schemas/context.schema.json)");
    return doc_.at(key);
  }
  template <class T>
  T get(const std::string& key) const {
    const auto& v = require(key);
    try {
      return v.get<T>();
    } catch (const nlohmann::json::exception&) {
      throw std::runtime_error("the host's context has a malformed '" + key + "': " + v.dump());
    }
  }

  nlohmann::json doc_;
  mutable std::vector<std::string> signals_;  // grows by signal_index() when the plant is unknown
};

}  // namespace arcmas::sdk
