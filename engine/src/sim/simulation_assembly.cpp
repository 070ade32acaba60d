// Assembly of a run: the plant and its signals, the agents, the
// orchestrator or controller, the metrics and the initial state.
#include "sim/simulation.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "arcmas/units.hpp"
#include "config/config_error.hpp"
#include "plant/noise.hpp"
#include "output/sha256.hpp"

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

const LoadedPlugin& load_plugin(PluginLoader& loader, const Document& doc, const std::string& pointer,
                                const std::string& name, arcmas_kind kind) {
  try {
    return loader.load(name, kind);
  } catch (const std::exception& e) {
    fail(doc, pointer, e.what());
  }
}

}  // namespace

Simulation::Simulation(Document& doc, const RunConfig& config, PluginLoader& loader)
    : config_(config) {
  for (const auto& dir : config.plugin_path) loader.add_search_dir(dir);
  prompts_ = PromptFiles::load(doc);
  const auto& plant = load_plugin(loader, doc, "/plant/plugin", config.plant_plugin, ARCMAS_KIND_PLANT);
  nlohmann::json context = {{"name", config.plant_plugin},
                            {"sample_period_s", to_seconds(config.sample_period)},
                            {"seed", config.seed}};
  plant_ = std::make_unique<PlantInstance>(plant, doc, "/plant/params", context);
  plant_description_ = plant_->describe();
  state_names_ = names_of(plant_description_.value("states", nlohmann::json::array()));
  input_names_ = names_of(plant_description_.value("inputs", nlohmann::json::array()));
  disturbance_names_ = names_of(plant_description_.value("disturbances", nlohmann::json::array()));
  if (state_names_.empty()) throw RunError("plant '" + config.plant_plugin + "' declares no states");

  build_signals(doc);
  router_ = std::make_unique<LlmRouter>(doc, loader, config.seed, config.agents.size());
  router_->set_deadline_s(config.llm_deadline_s);
  build_agents(doc, loader);
  build_arbiter(doc, loader);
  build_metrics(doc);
}

Simulation::~Simulation() = default;

void Simulation::build_signals(Document& doc) {
  // Disturbances: the plant's nominal values unless the scenario gives a profile.
  const auto& declared = plant_description_.value("disturbances", nlohmann::json::array());
  if (doc.json.contains("disturbances"))
    for (const auto& [name, _] : doc.json.at("disturbances").items())
      if (index_of(disturbance_names_, name) == disturbance_names_.size())
        fail(doc, "/disturbances/" + name,
             fmt::format("unknown disturbance '{}'; plant '{}' has {}", name, config_.plant_plugin,
                         join(disturbance_names_)));
  for (std::size_t j = 0; j < disturbance_names_.size(); ++j) {
    const std::string at = "/disturbances/" + disturbance_names_[j];
    nlohmann::json::json_pointer ptr(at);
    try {
      if (doc.json.contains(ptr))
        disturbance_profiles_.push_back(Profile::parse(doc.json.at(ptr), at));
      else
        disturbance_profiles_.push_back(Profile::parse(declared[j].value("nominal", 0.0), at));
    } catch (const KeyError& e) {
      fail(doc, e.pointer(), e.what());
    }
  }
  if (doc.json.contains("schedules"))
    for (const auto& [name, spec] : doc.json.at("schedules").items()) {
      const std::string at = "/schedules/" + name;
      if (index_of(state_names_, name) < state_names_.size() ||
          index_of(disturbance_names_, name) < disturbance_names_.size())
        fail(doc, at, "schedule '" + name + "' has the name of a plant signal");
      schedule_names_.push_back(name);
      try {
        schedule_profiles_.push_back(Profile::parse(spec, at));
      } catch (const KeyError& e) {
        fail(doc, e.pointer(), e.what());
      }
    }

  signal_names_ = state_names_;
  first_disturbance_signal_ = signal_names_.size();
  signal_names_.insert(signal_names_.end(), disturbance_names_.begin(), disturbance_names_.end());
  first_schedule_signal_ = signal_names_.size();
  signal_names_.insert(signal_names_.end(), schedule_names_.begin(), schedule_names_.end());
  signals_.assign(signal_names_.size(), 0.0);

  // Noise per measured state.
  noise_sigma_.assign(state_names_.size(), 0.0);
  noise_key_.resize(state_names_.size());
  for (std::size_t i = 0; i < state_names_.size(); ++i) noise_key_[i] = signal_key(state_names_[i]);
  for (const auto& [name, sigma] : config_.noise_sigma) {
    std::size_t i = index_of(state_names_, name);
    if (i == state_names_.size())
      fail(doc, "/noise/" + name,
           fmt::format("unknown measured signal '{}'; expected one of {}", name, join(state_names_)));
    noise_sigma_[i] = sigma;
  }

  // Actuators: a lag and an initial command per plant input.
  std::vector<double> lags(input_names_.size(), 0.0);
  initial_commands_.assign(input_names_.size(), 0.0);
  for (const auto& [mv, a] : config_.actuators) {
    std::size_t i = index_of(input_names_, mv);
    if (i == input_names_.size())
      fail(doc, "/actuators/" + mv,
           fmt::format("unknown MV '{}'; plant '{}' has {}", mv, config_.plant_plugin, join(input_names_)));
    lags[i] = to_seconds(a.lag);
    if (!a.initial.empty()) {
      std::size_t s = index_of(schedule_names_, a.initial);
      if (s == schedule_names_.size())
        fail(doc, "/actuators/" + mv + "/initial",
             fmt::format("unknown schedule '{}'; expected a number or one of {}", a.initial,
                         join(schedule_names_)));
      initial_commands_[i] = schedule_profiles_[s]->value(0);
    } else {
      initial_commands_[i] = a.initial_value;
    }
  }
  for (std::size_t i = 0; i < lags.size(); ++i)
    if (lags[i] > 0) act_inputs_.push_back(i);

  std::vector<const Profile*> dist;
  for (const auto& p : disturbance_profiles_) dist.push_back(p.get());
  system_ = std::make_unique<PlantSystem>(*plant_, state_names_.size(), lags, dist,
                                          plant_description_.value("jacobian", false));
  system_->set_commands(initial_commands_);

  // Columns of the trajectory and of the metrics' view.
  columns_ = {"t"};
  col_states_ = columns_.size();
  columns_.insert(columns_.end(), state_names_.begin(), state_names_.end());
  col_meas_ = columns_.size();
  for (const auto& s : state_names_) columns_.push_back(s + "_meas");
  col_cmd_ = columns_.size();
  columns_.insert(columns_.end(), input_names_.begin(), input_names_.end());
  col_act_ = columns_.size();
  for (std::size_t i : act_inputs_) columns_.push_back(input_names_[i] + "_act");
  col_dist_ = columns_.size();
  columns_.insert(columns_.end(), disturbance_names_.begin(), disturbance_names_.end());
  col_sched_ = columns_.size();
  columns_.insert(columns_.end(), schedule_names_.begin(), schedule_names_.end());
  column_values_.assign(columns_.size(), 0.0);

  // Initial state: given, or the steady state under the t = 0 inputs.
  x_ = steady_state();
  for (const auto& [name, value] : config_.initial_state) {
    std::size_t i = index_of(state_names_, name);
    if (i == state_names_.size())
      fail(doc, "/plant/initial/" + name,
           fmt::format("unknown state '{}'; expected one of {}", name, join(state_names_)));
    x_[i] = value;
  }
}

std::vector<double> Simulation::steady_state() const {
  // Newton on f(x) = 0 with the lag states at their commands; the Jacobian
  // by central differences so every plant gets the same treatment.
  const std::size_t n = state_names_.size(), N = system_->size();
  std::vector<double> x(N, 0.0);
  for (std::size_t i = 0; i < input_names_.size(); ++i)
    if (system_->lag_index(i) >= 0) x[static_cast<std::size_t>(system_->lag_index(i))] = initial_commands_[i];
  const auto& states = plant_description_.value("states", nlohmann::json::array());
  for (std::size_t i = 0; i < n; ++i) x[i] = states[i].value("guess", 0.0);
  std::vector<double> f(N), fp(N), fm(N);
  bool converged = false;
  for (int iter = 0; iter < 50 && !converged; ++iter) {
    system_->rhs(0.0, x.data(), f.data());
    double norm = 0;
    for (std::size_t i = 0; i < n; ++i) norm = std::max(norm, std::fabs(f[i]));
    if (norm < 1e-13 * std::max(1.0, *std::max_element(x.begin(), x.begin() + static_cast<long>(n),
                                                        [](double a, double b) { return std::fabs(a) < std::fabs(b); }))) {
      converged = true;
      break;
    }
    Eigen::MatrixXd J(n, n);
    for (std::size_t j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1.0, std::fabs(x[j]));
      auto xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      system_->rhs(0.0, xp.data(), fp.data());
      system_->rhs(0.0, xm.data(), fm.data());
      for (std::size_t i = 0; i < n; ++i) J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (fp[i] - fm[i]) / (2 * h);
    }
    Eigen::VectorXd rhs(n);
    for (std::size_t i = 0; i < n; ++i) rhs(static_cast<Eigen::Index>(i)) = -f[i];
    Eigen::VectorXd dx = J.fullPivLu().solve(rhs);
    for (std::size_t i = 0; i < n; ++i) x[i] += dx(static_cast<Eigen::Index>(i));
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) converged = false;
  if (!converged)
    throw RunError(fmt::format("no steady state found for plant '{}' under the t = 0 inputs; give one under "
                               "plant.initial",
                               config_.plant_plugin));
  return x;
}

void Simulation::build_agents(Document& doc, PluginLoader& loader) {
  for (std::size_t i = 0; i < config_.agents.size(); ++i) {
    const auto& c = config_.agents[i];
    Agent a;
    a.config = c;
    a.mv = index_of(input_names_, c.mv);
    if (a.mv == input_names_.size())
      fail(doc, c.pointer + "/mv",
           fmt::format("unknown MV '{}'; plant '{}' has {}", c.mv, config_.plant_plugin, join(input_names_)));
    const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, ARCMAS_KIND_OPERATOR);
    nlohmann::json context = {{"name", c.name},
                              {"mv", c.mv},
                              {"signals", signal_names_},
                              {"period_s", to_seconds(c.period)},
                              {"sample_period_s", to_seconds(config_.sample_period)},
                              {"initial_u", initial_commands_[a.mv]},
                              {"seed", config_.seed},
                              {"prompts", prompts_.context()}};
    LlmCallFn llm = [this, i, name = c.name](const std::string& backend, const std::string& request,
                                             arcmas_llm_reply* reply) {
      return router_->call(i, name, backend, request, reply);
    };
    a.instance = std::make_unique<OperatorInstance>(plugin, doc, c.pointer + "/params", context, llm);
    const auto described = a.instance->describe();
    a.log_every_poll = described.value("log", std::string{}) == "every_poll";
    a.concurrent = described.value("concurrent", false);
    agents_.push_back(std::move(a));
  }
  proposals_.assign(agents_.size(), 0.0);
  modes_.assign(agents_.size(), -1);
  std::size_t concurrent = 0;
  for (const auto& a : agents_) concurrent += a.concurrent ? 1 : 0;
  if (concurrent > 1) pool_ = std::make_unique<WorkerPool>(concurrent);
}

void Simulation::build_arbiter(Document& doc, PluginLoader& loader) {
  const auto& c = config_.arbiter;
  const auto kind = config_.arbiter_is_controller ? ARCMAS_KIND_CONTROLLER : ARCMAS_KIND_ORCHESTRATOR;
  const auto& plugin = load_plugin(loader, doc, c.pointer + "/plugin", c.plugin, kind);
  nlohmann::json agents = nlohmann::json::array();
  for (const auto& a : agents_) agents.push_back({{"name", a.config.name}, {"mv", a.config.mv}});
  nlohmann::json initial_mv = nlohmann::json::object();
  for (std::size_t i = 0; i < input_names_.size(); ++i) initial_mv[input_names_[i]] = initial_commands_[i];
  nlohmann::json context = {{"name", c.plugin},
                            {"agents", agents},
                            {"mvs", input_names_},
                            {"signals", signal_names_},
                            {"initial_mv", initial_mv},
                            {"period_s", to_seconds(c.period)},
                            {"sample_period_s", to_seconds(config_.sample_period)},
                            {"seed", config_.seed},
                            {"prompts", prompts_.context()}};
  arbiter_ = std::make_unique<ArbiterInstance>(plugin, doc, c.pointer + "/params", context);
  for (const auto& e : arbiter_->describe().value("elements", nlohmann::json::array()))
    elements_.push_back(e.get<std::string>());
  mv_out_ = initial_commands_;
  winners_.assign(input_names_.size(), -1);
  logged_winners_.assign(input_names_.size(), -2);
}

void Simulation::build_metrics(Document& doc) {
  MetricResolver r;
  r.signal = [this](const std::string& s, bool measured, const std::string& at) -> std::size_t {
    const std::string name = measured ? s + "_meas" : s;
    std::size_t i = index_of(columns_, name);
    if (i == columns_.size() || name == "t")
      throw KeyError(at, fmt::format("unknown signal '{}'; expected one of {}", name,
                                     join(std::vector<std::string>(columns_.begin() + 1, columns_.end()))));
    return i;
  };
  r.mv = [this](const std::string& mv, const std::string& at) -> int {
    std::size_t i = index_of(input_names_, mv);
    if (i == input_names_.size())
      throw KeyError(at, fmt::format("unknown MV '{}'; expected one of {}", mv, join(input_names_)));
    return static_cast<int>(i);
  };
  r.agent = [this](const std::string& name) -> std::size_t {
    for (std::size_t i = 0; i < agents_.size(); ++i)
      if (agents_[i].config.name == name) return i;
    return static_cast<std::size_t>(-1);
  };
  try {
    metrics_ = std::make_unique<MetricSet>(config_.metrics, r, input_names_.size());
  } catch (const KeyError& e) {
    fail(doc, e.pointer(), e.what());
  }
}

nlohmann::json Simulation::plugin_list() const {
  nlohmann::json out = nlohmann::json::array();
  auto add = [&](const std::string& role, const PluginInstance& p) {
    out.push_back({{"role", role},
                   {"plugin", p.plugin_name()},
                   {"version", p.plugin_version()},
                   {"file", p.path().filename().string()},
                   {"sha256", sha256_file(p.path())}});
  };
  add("plant", *plant_);
  for (const auto& a : agents_) add("agent:" + a.config.name, *a.instance);
  add(config_.arbiter_is_controller ? "controller" : "orchestrator", *arbiter_);
  for (auto& b : router_->plugin_list()) out.push_back(b);
  return out;
}

}  // namespace arcmas
