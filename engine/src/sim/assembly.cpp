// Assembly of a run: the plant and its signals, the agents, the
// orchestrator or controller, the metrics and the initial state.
#include "sim/assembly.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "arcmas/units.hpp"
#include "base/errors.hpp"
#include "output/log.hpp"
#include "plant/noise.hpp"
#include "base/sha256.hpp"
#include "sim/figure_spec.hpp"
#include "sim/final_clip.hpp"
#include "sim/initial_state.hpp"

namespace arcmas {

namespace {

std::vector<std::string> names_of(const nlohmann::json& list) {
  std::vector<std::string> out;
  if (list.is_array())
    for (const auto& e : list) out.push_back(e.at("name").get<std::string>());
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::size_t index_of(const std::vector<std::string>& v, const std::string& name) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), name) - v.begin());
}

[[noreturn]] void fail(const Document& doc, const std::string& pointer, const std::string& message) {
  throw ConfigError(locate(doc.map, pointer, message));
}

// A name no llm_backends entry defines would make every call fall through
// for the whole run; it is a mistake in the input, found before the first sample.
void check_backend_references(const Document& doc, const PluginInstance& instance, const LlmRouter& router) {
  for (const auto& [pointer, name] : instance.backend_references()) {
    if (router.has_backend(name)) continue;
    const auto names = router.backend_names();
    fail(doc, pointer,
         names.empty() ? fmt::format("no LLM backend named '{}'; expected a key of llm_backends, which is empty", name)
                       : fmt::format("no LLM backend named '{}'; expected one of {}", name, join(names)));
  }
}

// The absolute folder of the file that declares @p pointer (an agent), so a
// plugin can find files its parameters name relative to that file.
std::string declaring_dir(const Document& doc, const std::string& pointer) {
  std::filesystem::path dir = resolve_relative(doc, pointer, "declared").parent_path();
  if (dir.empty()) dir = std::filesystem::current_path();  // no file: an override, or a document made in memory
  return std::filesystem::absolute(dir).lexically_normal().string();
}

const LoadedPlugin& load_plugin(PluginLoader& loader, const Document& doc, const std::string& pointer,
                                const std::string& name, arcmas_kind kind) {
  try {
    return loader.load(name, kind);
  } catch (const std::exception& e) {
    fail(doc, pointer, e.what());
  }
}

}  // namespace

Assembly::Assembly(Document& doc, const RunConfig& config, PluginLoader& loader, ConfigPart part,
                   const LlmReplay* replay, FinalClipPolicy final_clips)
    : config(config), final_clips_(final_clips) {
  for (const auto& dir : config.plugin_path) loader.add_search_dir(dir);
  if (part == ConfigPart::architecture) {
    build_architecture_alone(doc, loader);
    return;
  }
  const bool scenario_only = part == ConfigPart::scenario;
  if (!scenario_only) prompts = PromptFiles::load(doc);
  const auto& plant_plugin = load_plugin(loader, doc, "/plant/plugin", config.plant_plugin, ARCMAS_KIND_PLANT);
  nlohmann::json context = {{"name", config.plant_plugin},
                            {"sample_period_s", to_seconds(config.sample_period)},
                            {"seed", config.seed}};
  plant = std::make_unique<PlantInstance>(plant_plugin, doc, "/plant/params", context);
  plant_description = plant->describe();
  state_names = names_of(plant_description.value("states", nlohmann::json::array()));
  input_names = names_of(plant_description.value("inputs", nlohmann::json::array()));
  disturbance_names = names_of(plant_description.value("disturbances", nlohmann::json::array()));
  if (state_names.empty()) throw RunError("plant '" + config.plant_plugin + "' declares no states");
  try {
    growth = plant->read_growth(plant_description);
  } catch (const std::exception& e) {
    fail(doc, "/plant/plugin", e.what());
  }
  try {
    inputs = read_input_infos(plant_description, config.plant_plugin);
  } catch (const std::exception& e) {
    // A describe() the host cannot use: the plant chosen cannot run.
    fail(doc, "/plant/plugin", e.what());
  }
  for (const auto& in : inputs)
    if (!in.range_given)
      host_logger().warn(
          "plant '{}' gives input '{}' no range (describe() min and max); the agents and metrics "
          "assume {} to {}, and the host does not clip its commands",
          config.plant_plugin, in.signal.name, in.min, in.max);
  mv_info = mv_info_json(inputs);

  build_signals(doc);
  if (scenario_only) {
    build_columns();
    build_metrics(doc, true);
    return;
  }
  router = std::make_unique<LlmRouter>(doc, loader, config.seed, replay);
  router->set_deadline_s(config.llm_deadline_s);
  build_agents(doc, loader);
  build_arbiter(doc, loader);
  read_network(doc);
  if (config.supervisor) build_supervisor(doc, loader);
  build_columns();
  build_metrics(doc, false);
}

Assembly::~Assembly() = default;

void Assembly::build_architecture_alone(Document& doc, PluginLoader& loader) {
  prompts = PromptFiles::load(doc);
  // No plant: its MVs are taken to be those the agents drive, and a period
  // the scenario would give ("sample", "operator") to be 1 s.
  for (const auto& c : config.agents)
    if (index_of(input_names, c.mv) == input_names.size()) input_names.push_back(c.mv);
  const auto period_s = [](SimTime p) { return p > 0 ? to_seconds(p) : 1.0; };
  for (const auto& c : config.agents) {
    const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, ARCMAS_KIND_OPERATOR);
    const nlohmann::json context = {{"name", c.name},
                                    {"mv", c.mv},
                                    {"signals", nlohmann::json::array()},
                                    {"signal_info", nlohmann::json::object()},
                                    {"mv_info", nlohmann::json::object()},
                                    {"period_s", period_s(c.period)},
                                    {"sample_period_s", 1.0},
                                    {"initial_u", 0.0},
                                    {"seed", config.seed},
                                    {"prompts", prompts.context()},
                                    {"dir", declaring_dir(doc, c.pointer)},
                                    {"plant_unknown", true}};
    (void)OperatorInstance(plugin, doc, c.pointer + "/params", context);
  }
  // A controller, and a supervisor, are created only with a scenario: what
  // they check is the plant's MVs and the orchestrator's run-time network.
  if (config.arbiter_is_controller || config.arbiter.plugin.empty()) return;
  const auto& c = config.arbiter;
  const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, ARCMAS_KIND_ORCHESTRATOR);
  nlohmann::json agent_list = nlohmann::json::array();
  for (const auto& a : config.agents) agent_list.push_back({{"name", a.name}, {"mv", a.mv}});
  nlohmann::json initial_mv = nlohmann::json::object();
  for (const auto& mv : input_names) initial_mv[mv] = 0.0;
  const nlohmann::json context = {{"name", c.plugin},
                                  {"agents", agent_list},
                                  {"mvs", input_names},
                                  {"signals", nlohmann::json::array()},
                                  {"signal_info", nlohmann::json::object()},
                                  {"mv_info", nlohmann::json::object()},
                                  {"cvs", nlohmann::json::array()},
                                  {"initial_mv", initial_mv},
                                  {"period_s", period_s(c.period)},
                                  {"sample_period_s", 1.0},
                                  {"seed", config.seed},
                                  {"prompts", prompts.context()},
                                  {"plant_unknown", true}};
  (void)ArbiterInstance(plugin, doc, c.pointer + "/params", context);
}

void Assembly::build_signals(Document& doc) {
  try {
    for (const auto& o : read_output_infos(plant_description, config.plant_plugin)) {
      const std::string& name = o.signal.name;
      if (index_of(state_names, name) < state_names.size() || index_of(output_names, name) < output_names.size() ||
          index_of(input_names, name) < input_names.size() ||
          index_of(disturbance_names, name) < disturbance_names.size())
        throw std::runtime_error(fmt::format("plant '{}': output '{}' has the name of another of its signals",
                                             config.plant_plugin, name));
      output_names.push_back(name);
    }
  } catch (const std::exception& e) {
    fail(doc, "/plant/plugin", e.what());
  }
  // Disturbances: the plant's nominal values unless the scenario gives a profile.
  const auto& declared = plant_description.value("disturbances", nlohmann::json::array());
  if (doc.json.contains("disturbances"))
    for (const auto& [name, _] : doc.json.at("disturbances").items())
      if (index_of(disturbance_names, name) == disturbance_names.size())
        fail(doc, "/disturbances/" + name,
             fmt::format("unknown disturbance '{}'; plant '{}' has {}", name, config.plant_plugin,
                         join(disturbance_names)));
  for (std::size_t j = 0; j < disturbance_names.size(); ++j) {
    const std::string at = "/disturbances/" + disturbance_names[j];
    nlohmann::json::json_pointer ptr(at);
    try {
      if (doc.json.contains(ptr))
        disturbance_profiles.push_back(Profile::parse(doc.json.at(ptr), at));
      else
        disturbance_profiles.push_back(Profile::parse(declared[j].value("nominal", 0.0), at));
    } catch (const KeyError& e) {
      fail(doc, e.pointer(), e.what());
    }
  }
  if (doc.json.contains("schedules"))
    for (const auto& [name, spec] : doc.json.at("schedules").items()) {
      const std::string at = "/schedules/" + name;
      if (index_of(state_names, name) < state_names.size() ||
          index_of(output_names, name) < output_names.size() ||
          index_of(disturbance_names, name) < disturbance_names.size())
        fail(doc, at, "schedule '" + name + "' has the name of a plant signal");
      schedule_names.push_back(name);
      try {
        schedule_profiles.push_back(Profile::parse(spec, at));
      } catch (const KeyError& e) {
        fail(doc, e.pointer(), e.what());
      }
    }

  // Units and prompt formats of what agents observe.
  std::vector<SignalInfo> observed;
  try {
    state_descriptions = read_state_descriptions(plant_description, config.plant_plugin);
    for (const auto& d : state_descriptions) observed.push_back(SignalInfo{d.name, d.unit, d.format});
    for (auto& o : read_output_infos(plant_description, config.plant_plugin)) observed.push_back(std::move(o.signal));
    for (auto& d : read_disturbance_infos(plant_description, config.plant_plugin)) observed.push_back(std::move(d));
  } catch (const std::exception& e) {
    // A describe() the host cannot use: the plant chosen cannot run.
    fail(doc, "/plant/plugin", e.what());
  }
  for (const auto& name : schedule_names) observed.push_back(SignalInfo{name, "", kDefaultSignalFormat});
  signal_info = signal_info_json(observed);

  signal_names = state_names;
  first_output_signal = signal_names.size();
  signal_names.insert(signal_names.end(), output_names.begin(), output_names.end());
  first_disturbance_signal = signal_names.size();
  signal_names.insert(signal_names.end(), disturbance_names.begin(), disturbance_names.end());
  first_schedule_signal = signal_names.size();
  signal_names.insert(signal_names.end(), schedule_names.begin(), schedule_names.end());

  // Noise per measured signal: the states, then the outputs.
  const std::vector<std::string> measured(signal_names.begin(),
                                          signal_names.begin() + static_cast<std::ptrdiff_t>(first_disturbance_signal));
  noise_sigma.assign(measured.size(), 0.0);
  noise_key.resize(measured.size());
  for (std::size_t i = 0; i < measured.size(); ++i) noise_key[i] = signal_key(measured[i]);
  for (const auto& [name, sigma] : config.noise_sigma) {
    std::size_t i = index_of(measured, name);
    if (i == measured.size())
      fail(doc, "/noise/" + name,
           fmt::format("unknown measured signal '{}'; expected one of {}", name, join(measured)));
    noise_sigma[i] = sigma;
  }

  // Actuators: a lag and an initial command per plant input. The command
  // at t = 0 is the scenario's (a number or a schedule), else the input's
  // nominal from describe(); with neither the run is refused: a silent 0
  // may be far from where the plant can start.
  std::vector<double> lags(input_names.size(), 0.0);
  initial_commands.assign(input_names.size(), 0.0);
  std::vector<char> initial_given(input_names.size(), 0);
  for (const auto& [mv, a] : config.actuators) {
    std::size_t i = index_of(input_names, mv);
    if (i == input_names.size())
      fail(doc, "/actuators/" + mv,
           fmt::format("unknown MV '{}'; plant '{}' has {}", mv, config.plant_plugin, join(input_names)));
    // A plant that steps itself is never integrated by the host, so the
    // host cannot add a lag state to it (abi.h, do_step).
    if (growth.self_stepping && a.lag > 0)
      fail(doc, "/actuators/" + mv + "/lag",
           fmt::format("plant '{}' steps itself, so the host gives its inputs no lag; model the actuator in the "
                       "plant, or drop the lag",
                       config.plant_plugin));
    lags[i] = to_seconds(a.lag);
    if (!a.initial.empty()) {
      std::size_t s = index_of(schedule_names, a.initial);
      if (s == schedule_names.size())
        fail(doc, "/actuators/" + mv + "/initial",
             fmt::format("unknown schedule '{}'; expected a number or one of {}", a.initial,
                         join(schedule_names)));
      initial_commands[i] = schedule_profiles[s]->value(0);
      initial_given[i] = 1;
    } else if (a.initial_value) {
      initial_commands[i] = *a.initial_value;
      initial_given[i] = 1;
    }
  }
  for (std::size_t i = 0; i < input_names.size(); ++i) {
    if (initial_given[i]) continue;
    const std::string& mv = input_names[i];
    if (i < inputs.size() && inputs[i].nominal) {
      initial_commands[i] = *inputs[i].nominal;
      continue;
    }
    const bool entry = config.actuators.count(mv) > 0;
    fail(doc, entry ? "/actuators/" + mv : doc.json.contains("actuators") ? "/actuators" : "/plant/plugin",
         fmt::format("MV '{}' has no initial value: give actuators.{}.initial (a number or a schedule); "
                     "plant '{}' declares no nominal for it",
                     mv, mv, config.plant_plugin));
  }
  for (std::size_t i = 0; i < lags.size(); ++i)
    if (lags[i] > 0) columns.lagged_inputs.push_back(i);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const auto& in = inputs[i];
    // A nominal is checked against the range when describe() is read.
    if (in.range_given && !(initial_commands[i] >= in.min && initial_commands[i] <= in.max))
      fail(doc, "/actuators/" + in.signal.name + "/initial",
           fmt::format("the initial value of '{}' is {}, outside its range {} to {} {}", in.signal.name,
                       initial_commands[i], in.min, in.max, in.signal.unit));
  }

  std::vector<const Profile*> dist;
  for (const auto& p : disturbance_profiles) dist.push_back(p.get());
  system = std::make_unique<PlantSystem>(*plant, state_names.size(), lags, dist,
                                         plant->has_jacobian());
  system->set_commands(initial_commands);
  system->set_growth(growth);
  if (config.solver.communication_step_given && !growth.self_stepping)
    fail(doc, "/plant/communication_step",
         fmt::format("plant '{}' is integrated by the host's solver; a communication step is for a plant that "
                     "steps itself (describe() \"stepping\": \"self\")",
                     config.plant_plugin));

  // Initial state: each state given, or solved for the steady state under
  // the t = 0 inputs with the given ones held (initial_state.hpp).
  std::vector<std::optional<double>> given(state_names.size());
  for (const auto& [name, value] : config.initial_state) {
    std::size_t i = index_of(state_names, name);
    if (i == state_names.size())
      fail(doc, "/plant/initial/" + name,
           fmt::format("unknown state '{}'; expected one of {}", name, join(state_names)));
    given[i] = value;
  }
  if (growth.self_stepping) {
    // No derivatives, so no steady state: a state not given starts at the
    // plant's own start value, its describe() "guess" (an FMU's start).
    const auto& listed = plant_description.at("states");
    const nlohmann::json::json_pointer initial_at("/plant/initial");
    const nlohmann::json asked = doc.json.contains(initial_at) ? doc.json.at(initial_at) : nlohmann::json();
    const auto refuse_solve = [&](const std::string& at) {
      fail(doc, at,
           fmt::format("plant '{}' steps itself and has no steady state to solve for; give a number, or leave the "
                       "state out to start at the plant's own start value",
                       config.plant_plugin));
    };
    if (asked.is_string()) refuse_solve("/plant/initial");
    for (std::size_t i = 0; i < given.size(); ++i) {
      if (asked.is_object() && asked.contains(state_names[i]) && asked.at(state_names[i]).is_string())
        refuse_solve(child_pointer("/plant/initial", state_names[i]));
      if (given[i]) continue;
      if (listed[i].contains("guess")) {
        given[i] = state_descriptions[i].guess;
        continue;
      }
      fail(doc, doc.json.at("plant").contains("initial") ? "/plant/initial" : "/plant",
           fmt::format("plant '{}' steps itself and has no steady state to solve for, and gives no start value "
                       "(\"guess\") for state '{}'; give it under plant.initial",
                       config.plant_plugin, state_names[i]));
    }
  }
  try {
    initial_state = arcmas::initial_state(*system, state_descriptions, given, initial_commands,
                                          !growth.self_stepping && plant_has_steady_state(plant_description),
                                          config.plant_plugin);
  } catch (const InitialStateError& e) {
    fail(doc, doc.json.at("plant").contains("initial") ? "/plant/initial" : "/plant", e.what());
  }
}

void Assembly::build_columns() {
  // Columns of the trajectory and of the metrics' view.
  auto& c = columns;
  auto& names = c.names;
  names = {"t"};
  c.states = names.size();
  names.insert(names.end(), state_names.begin(), state_names.end());
  names.insert(names.end(), output_names.begin(), output_names.end());  // beside the states
  c.measured = names.size();
  for (const auto& s : state_names) names.push_back(s + "_meas");
  for (const auto& s : output_names) names.push_back(s + "_meas");
  c.commands = names.size();
  names.insert(names.end(), input_names.begin(), input_names.end());
  c.lagged = names.size();
  for (std::size_t i : c.lagged_inputs) names.push_back(input_names[i] + "_act");
  c.disturbances = names.size();
  names.insert(names.end(), disturbance_names.begin(), disturbance_names.end());
  c.schedules = names.size();
  names.insert(names.end(), schedule_names.begin(), schedule_names.end());
}

void Assembly::build_agents(Document& doc, PluginLoader& loader) {
  for (std::size_t i = 0; i < config.agents.size(); ++i) {
    const auto& c = config.agents[i];
    AgentSlot a;
    a.config = c;
    a.mv = index_of(input_names, c.mv);
    if (a.mv == input_names.size())
      fail(doc, c.pointer + "/mv",
           fmt::format("unknown MV '{}'; plant '{}' has {}", c.mv, config.plant_plugin, join(input_names)));
    const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, ARCMAS_KIND_OPERATOR);
    nlohmann::json context = {{"name", c.name},
                              {"mv", c.mv},
                              {"signals", signal_names},
                              {"signal_info", signal_info},
                              {"mv_info", mv_info},
                              {"period_s", to_seconds(c.period)},
                              {"sample_period_s", to_seconds(config.sample_period)},
                              {"initial_u", initial_commands[a.mv]},
                              // RunDirectory keeps agent records unless the level is metrics.
                              {"records", config.outputs.level != OutputConfig::Level::metrics},
                              {"seed", config.seed},
                              {"prompts", prompts.context()},
                              {"dir", declaring_dir(doc, c.pointer)}};
    a.instance = std::make_unique<OperatorInstance>(plugin, doc, c.pointer + "/params", context,
                                                    llm_caller(LlmCallerKind::agent, c.name));
    check_backend_references(doc, *a.instance, *router);
    const auto described = a.instance->describe();
    a.log_every_poll = described.value("log", std::string{}) == "every_poll";
    a.concurrent = described.value("concurrent", false);
    // A thread pays only for a poll that may wait: the agent's own word,
    // and the router's on every backend the agent's params name.
    bool may_block = described.value("may_block", true);
    for (const auto& [pointer, backend] : a.instance->backend_references()) may_block |= router->may_block(backend);
    a.pooled = a.concurrent && may_block;
    a.reports_mode = described.value("reports_mode", true);
    if (described.contains("cv") && described.at("cv").is_string()) a.cv = described.at("cv").get<std::string>();
    agents.push_back(std::move(a));
  }
  std::size_t pooled = 0;
  for (const auto& a : agents) pooled += a.pooled ? 1 : 0;
  if (pooled > 1) pool = std::make_unique<WorkerPool>(pooled);
}

void Assembly::build_arbiter(Document& doc, PluginLoader& loader) {
  const auto& c = config.arbiter;
  const auto kind = config.arbiter_is_controller ? ARCMAS_KIND_CONTROLLER : ARCMAS_KIND_ORCHESTRATOR;
  const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, kind);
  nlohmann::json agent_list = nlohmann::json::array();
  for (const auto& a : agents) agent_list.push_back({{"name", a.config.name}, {"mv", a.config.mv}});
  nlohmann::json initial_mv = nlohmann::json::object();
  for (std::size_t i = 0; i < input_names.size(); ++i) initial_mv[input_names[i]] = initial_commands[i];
  nlohmann::json context = {{"name", c.plugin},
                            {"agents", agent_list},
                            {"mvs", input_names},
                            {"signals", signal_names},
                            {"signal_info", signal_info},
                            {"mv_info", mv_info},
                            {"cvs", state_names},
                            {"initial_mv", initial_mv},
                            {"period_s", to_seconds(c.period)},
                            {"sample_period_s", to_seconds(config.sample_period)},
                            {"seed", config.seed},
                            {"prompts", prompts.context()}};
  // A controller may ask an LLM itself; an orchestrator only combines proposals.
  LlmCallFn llm = config.arbiter_is_controller ? llm_caller(LlmCallerKind::controller, c.plugin) : LlmCallFn{};
  arbiter = std::make_unique<ArbiterInstance>(plugin, doc, c.pointer + "/params", context, llm);
  check_backend_references(doc, *arbiter, *router);
  const nlohmann::json described = arbiter->describe();
  for (const auto& e : described.value("elements", nlohmann::json::array()))
    elements.push_back(e.get<std::string>());
  conditioning.assign(elements.size(), 0);
  for (const auto& e : described.value("conditioning", nlohmann::json::array())) {
    const std::string name = e.is_string() ? e.get<std::string>() : e.dump();
    const std::size_t i = index_of(elements, name);
    if (i == elements.size())
      throw RunError(fmt::format("{} names '{}' as a conditioning stage, but it is none of its elements ({})",
                                 c.plugin, name, join(elements)));
    conditioning[i] = 1;
  }
  if (config.arbiter_is_controller && !config.conditioning.empty()) {
    // The host's own stages, named after the controller's elements.
    bool clip = false, rate = false;
    for (const auto& m : config.conditioning) {
      clip = clip || m.clip.has_value();
      rate = rate || m.rate_limit.has_value();
    }
    auto add_stage = [&](const char* name) -> int32_t {
      if (index_of(elements, name) < elements.size())
        fail(doc, c.pointer + "/conditioning",
             fmt::format("{} already names an element '{}'; it cannot also be the host's conditioning", c.plugin, name));
      elements.push_back(name);
      conditioning.push_back(1);
      return static_cast<int32_t>(elements.size() - 1);
    };
    const int32_t clip_element = clip ? add_stage("clip") : -1;
    const int32_t rate_element = rate ? add_stage("rate_limit") : -1;
    command_conditioning = CommandConditioning(doc, config.conditioning, input_names, initial_commands,
                                               to_seconds(c.period), clip_element, rate_element);
  }
}

void Assembly::read_network(Document& doc) {
  places.assign(input_names.size(), std::vector<StagePlace>(elements.size()));
  mv_bounds.assign(input_names.size(), MvBounds{});
  final_clips.assign(input_names.size(), FinalClip{});
  request_sources.assign(input_names.size(), std::vector<RequestSource>(elements.size()));
  for (std::size_t m = 0; m < inputs.size() && m < input_names.size(); ++m)
    if (inputs[m].range_given) mv_bounds[m].range = std::make_pair(inputs[m].min, inputs[m].max);
  if (config.arbiter_is_controller) {
    // A controller conditions its own outputs; the host's clip, if the
    // architecture declares one, is its final clip.
    for (const auto& c : config.conditioning) {
      const std::size_t m = index_of(input_names, c.mv);
      if (m < input_names.size() && c.clip) mv_bounds[m].clip = c.clip;
    }
    return;
  }
  const nlohmann::json described = arbiter->describe();
  if (!described.contains("network") || !described.at("network").is_object()) return;
  network = described.at("network");
  // {"<mv>": [{"stage": k, "selector": kind, "members": [names]}]}, a clip
  // stage with its "lo" and "hi", a constant init with its "value"; an
  // element in several stages of one MV is placed at the last of them.
  for (std::size_t m = 0; m < input_names.size(); ++m) {
    const auto it = network.find(input_names[m]);
    if (it == network.end() || !it->is_array()) continue;
    for (const auto& st : *it) {
      if (!st.is_object() || !st.contains("stage") || !st.at("stage").is_number_integer()) continue;
      const int k = st.at("stage").get<int>();
      const std::string kind = st.value("selector", std::string{});
      for (const auto& member : st.value("members", nlohmann::json::array())) {
        if (!member.is_string()) continue;
        const std::string name = member.get<std::string>();
        const std::size_t e = index_of(elements, name);
        if (e < elements.size()) {
          places[m][e] = StagePlace{k, kind};
          RequestSource& src = request_sources[m][e];
          if (kind == "init" && st.contains("value") && st.at("value").is_number()) {
            src = {RequestSource::Kind::constant, 0, st.at("value").get<double>()};
          } else if (kind == "init") {
            if (const std::size_t sig = index_of(signal_names, name); sig < signal_names.size())
              src = {RequestSource::Kind::signal, sig, 0.0};
          } else if (const std::size_t ag = index_of_agent(name); ag < agents.size()) {
            src = {RequestSource::Kind::agent, ag, 0.0};
          }
        }
        for (auto& agent : agents)
          if (agent.mv == m && agent.config.name == name) {
            agent.priority = k;
            agent.selector = kind;
          }
      }
    }
    FinalClip clip = final_clip_of(*it, input_names[m], inputs[m]);
    if (clip.clip) mv_bounds[m].clip = clip.clip;
    if (final_clips_ == FinalClipPolicy::enforce) {
      if (clip.verdict == FinalClip::Verdict::outside)
        fail(doc, fmt::format("{}/params/mvs/{}/{}/clip", config.arbiter.pointer, input_names[m], clip.stage),
             clip.message);
      if (clip.verdict == FinalClip::Verdict::missing)
        host_logger().warn("{}: {}", config.arbiter.plugin, clip.message);
    }
    final_clips[m] = std::move(clip);
  }
}

void Assembly::build_supervisor(Document& doc, PluginLoader& loader) {
  const auto& c = *config.supervisor;
  if (!arbiter->has_tunables())
    fail(doc, c.pointer + "/plugin",
         fmt::format("a supervisor needs an orchestrator with tunables; '{}' declares none", config.arbiter.plugin));
  const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, ARCMAS_KIND_SUPERVISOR);
  nlohmann::json agent_list = nlohmann::json::array();
  for (const auto& a : agents) {
    auto opt = [](const std::string& v) { return v.empty() ? nlohmann::json() : nlohmann::json(v); };
    agent_list.push_back({{"name", a.config.name},
                          {"mv", a.config.mv},
                          {"cv", opt(a.cv)},
                          {"selector", opt(a.selector)},
                          {"priority", a.priority >= 0 ? nlohmann::json(a.priority) : nlohmann::json()}});
  }
  nlohmann::json context = {{"name", c.plugin},
                            {"seed", config.seed},
                            {"sample_period_s", to_seconds(config.sample_period)},
                            {"period_s", to_seconds(c.period)},
                            {"rate_window_s", to_seconds(c.rate_window)},
                            {"signals", signal_names},
                            {"signal_info", signal_info},
                            {"mv_info", mv_info},
                            {"cvs", state_names},
                            {"mvs", input_names},
                            {"agents", agent_list},
                            {"tunables", arbiter->tunables().at("tunables")},
                            {"network", network},
                            {"llm_backends", router->backend_names()},
                            {"prompts", prompts.context()}};
  supervisor = std::make_unique<SupervisorInstance>(plugin, doc, c.pointer + "/params", context,
                                                    llm_caller(LlmCallerKind::supervisor, c.plugin));
  check_backend_references(doc, *supervisor, *router);
}

void Assembly::build_metrics(Document& doc, bool scenario_only) {
  MetricResolver r;
  r.signal = [this](const std::string& s, bool measured, const std::string& at) -> std::size_t {
    const std::string name = measured ? s + "_meas" : s;
    const auto& names = columns.names;
    std::size_t i = index_of(names, name);
    if (i == names.size() || name == "t")
      throw KeyError(at, fmt::format("unknown signal '{}'; expected one of {}", name,
                                     join(std::vector<std::string>(names.begin() + 1, names.end()))));
    return i;
  };
  r.mv = [this](const std::string& mv, const std::string& at) -> int {
    std::size_t i = index_of(input_names, mv);
    if (i == input_names.size())
      throw KeyError(at, fmt::format("unknown MV '{}'; expected one of {}", mv, join(input_names)));
    return static_cast<int>(i);
  };
  if (scenario_only) {
    // The architecture is not known: any agent or stage it may name is
    // taken to exist (the first, a conditioning stage).
    r.agent = [](const std::string&) { return std::size_t{0}; };
    r.element = [](const std::string&) { return 0; };
    r.conditioning = {1};
  } else {
    r.agent = [this](const std::string& name) { return index_of_agent(name); };
    r.element = [this](const std::string& name) {
      const std::size_t i = index_of(elements, name);
      return i == elements.size() ? -1 : static_cast<int>(i);
    };
    r.conditioning = conditioning;
    r.reports_mode = [this](std::size_t agent) { return agents.at(agent).reports_mode; };
  }
  r.mv_range = [this](std::size_t column) -> std::optional<std::pair<double, double>> {
    const auto& names = columns.names;
    if (column >= names.size()) return std::nullopt;
    for (const auto& in : inputs)
      if (names[column] == in.signal.name || names[column] == in.signal.name + "_act")
        return std::make_pair(in.min, in.max - in.min);
    return std::nullopt;
  };
  try {
    metrics = std::make_unique<MetricSet>(config.metrics, r, input_names.size());
    // The figures' panels name trajectory columns as the metrics do.
    check_figure_spec(doc.json, [&r](const std::string& name, const std::string& at) { r.signal(name, false, at); });
  } catch (const KeyError& e) {
    fail(doc, e.pointer(), e.what());
  }
}

LlmCallFn Assembly::llm_caller(LlmCallerKind kind, const std::string& name) {
  const std::size_t caller = router->add_caller(kind, name);
  return [this, caller](const std::string& backend, std::string_view request, arcmas_llm_reply2* reply) {
    return router->call(caller, backend, request, reply);
  };
}

std::size_t Assembly::index_of_agent(const std::string& name) const {
  for (std::size_t i = 0; i < agents.size(); ++i)
    if (agents[i].config.name == name) return i;
  return static_cast<std::size_t>(-1);
}

std::vector<SimTime> Assembly::breakpoints(SimTime end) const {
  std::vector<SimTime> breaks;
  for (const auto* group : {&disturbance_profiles, &schedule_profiles})
    for (const auto& p : *group)
      for (SimTime b : p->breakpoints(end)) breaks.push_back(b);
  std::sort(breaks.begin(), breaks.end());
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
  return breaks;
}

nlohmann::json Assembly::plugin_list() const {
  nlohmann::json out = nlohmann::json::array();
  // Six agents of one plugin share its file: hash each file once.
  std::map<std::filesystem::path, std::string> hashes;
  auto hash = [&](const std::filesystem::path& file) -> const std::string& {
    auto it = hashes.find(file);
    if (it == hashes.end()) it = hashes.emplace(file, sha256_file(file)).first;
    return it->second;
  };
  auto add = [&](const std::string& role, const PluginInstance& p) {
    out.push_back({{"role", role},
                   {"plugin", p.plugin_name()},
                   {"version", p.plugin_version()},
                   {"file", p.path().filename().string()},
                   {"sha256", hash(p.path())}});
    // Which llm_backends entries it asks, so a reader of the manifest can
    // tell which model answered which role.
    nlohmann::json backends = nlohmann::json::array();
    for (const auto& [pointer, name] : p.backend_references()) backends.push_back(name);
    if (!backends.empty()) out.back()["backends"] = backends;
  };
  add("plant", *plant);
  for (const auto& a : agents) add("agent:" + a.config.name, *a.instance);
  add(config.arbiter_is_controller ? "controller" : "orchestrator", *arbiter);
  if (supervisor) add("supervisor", *supervisor);
  for (auto& b : router->plugin_list()) out.push_back(b);
  return out;
}

nlohmann::json Assembly::model_files() const {
  nlohmann::json out = nlohmann::json::array();
  auto add = [&](const std::string& role, const PluginInstance& p) {
    for (const auto& [pointer, file] : p.file_parameters()) {
      nlohmann::json entry{{"role", role}, {"pointer", pointer}, {"file", file.string()}, {"sha256", sha256_file(file)}};
      const std::string key = pointer.substr(pointer.rfind('/') + 1);
      if (role == "plant" && plant_description.contains(key) && plant_description.at(key).is_object()) {
        nlohmann::json about = plant_description.at(key);
        about.erase("variables");
        entry["describes"] = {{key, about}};
      }
      out.push_back(std::move(entry));
    }
  };
  add("plant", *plant);
  for (const auto& a : agents) add("agent:" + a.config.name, *a.instance);
  add(config.arbiter_is_controller ? "controller" : "orchestrator", *arbiter);
  if (supervisor) add("supervisor", *supervisor);
  return out;
}

RunState initial_run_state(const Assembly& a) {
  RunState s;
  s.x = a.initial_state;
  s.signals.assign(a.signal_names.size(), 0.0);
  s.outputs.assign(a.output_names.size(), 0.0);
  s.proposals.assign(a.agents.size(), 0.0);
  s.modes.assign(a.agents.size(), -1);
  s.mode_names.assign(a.agents.size(), std::string{});
  s.polled.assign(a.agents.size(), 0);
  s.proposed.assign(a.agents.size(), 0);
  s.mv = a.initial_commands;
  s.winners.assign(a.input_names.size(), -1);
  s.conditioned.assign(a.input_names.size(), -1);
  s.tied.assign(a.input_names.size(), kTiedNone);
  s.at_bound.assign(a.input_names.size(), 0);
  return s;
}

}  // namespace arcmas
