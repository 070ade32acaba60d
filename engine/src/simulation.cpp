#include "simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "arcmas/units.hpp"
#include "config_error.hpp"
#include "json_line.hpp"
#include "noise.hpp"
#include "sha256.hpp"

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
                              {"seed", config_.seed}};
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
                            {"seed", config_.seed}};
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

// ---- the loop ------------------------------------------------------------

void Simulation::on_breakpoint(SimTime t) {
  system_->refresh_disturbances(t);
  reinit_ = true;
}

void Simulation::on_sample(SimTime t) {
  const bool noisy = t >= 0;
  for (std::size_t i = 0; i < state_names_.size(); ++i) {
    double y = x_[i];
    if (noisy && noise_sigma_[i] > 0) y += noise_sigma_[i] * gaussian(config_.seed, noise_key_[i], t);
    signals_[i] = y;
  }
  system_->disturbances_at(to_seconds(t), d_scratch_);
  for (std::size_t j = 0; j < d_scratch_.size(); ++j) signals_[first_disturbance_signal_ + j] = d_scratch_[j];
  for (std::size_t k = 0; k < schedule_profiles_.size(); ++k)
    signals_[first_schedule_signal_ + k] = schedule_profiles_[k]->value(t);
}

void Simulation::on_poll(SimTime t, std::size_t i) {
  Agent& a = agents_[i];
  arcmas_observation obs{t, signals_.data(), signals_.size()};
  arcmas_proposal p = a.instance->propose(obs);
  if (!std::isfinite(p.u))
    throw RunError(fmt::format("agent '{}' proposed a non-finite value at t = {} s", a.config.name,
                               to_seconds(t)));
  proposals_[i] = p.u;
  a.mode = p.mode;
  a.mode_name = p.mode_name ? p.mode_name : "";  // copied: valid only until the next call
  modes_[i] = p.mode;
  a.polled = true;
}

void Simulation::on_polls(SimTime t, const std::vector<std::size_t>& agents) {
  // The cassette gets this poll's calls even if an agent throws.
  struct PollScope {
    LlmRouter& router;
    PollScope(LlmRouter& r, SimTime t) : router(r) { router.begin_poll(t); }
    ~PollScope() { router.end_poll(); }
  } scope(*router_, t);
  if (agents.size() == 1 || !pool_) {
    for (std::size_t i : agents) on_poll(t, i);
    return;
  }
  std::vector<std::function<void()>> jobs;
  for (std::size_t i : agents) jobs.emplace_back([this, t, i] { on_poll(t, i); });
  auto errors = pool_->run(jobs);
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

void Simulation::record_llm_calls(const std::filesystem::path& path) {
  if (!router_->empty()) router_->record_to(path);
}

nlohmann::json Simulation::metrics() const {
  nlohmann::json out = metrics_->values();
  // Counters the agents keep (fall-throughs, ...), summed by name.
  // A counter never replaces a metric the scenario declared.
  const nlohmann::json declared = out;
  for (const auto& a : agents_) {
    auto vt = a.instance->counters();
    for (const auto& [k, v] : vt.items()) {
      if (!v.is_number()) continue;
      const std::string name = declared.contains(k) ? "agents_" + k : k;
      out[name] = out.value(name, 0.0) + v.get<double>();
    }
  }
  if (!router_->empty()) out["llm_calls"] = static_cast<double>(router_->calls_sent());
  return out;
}

void Simulation::log_agent(SimTime t, std::size_t i, bool won, Recorder* rec) {
  Agent& a = agents_[i];
  const bool due = a.log_every_poll || a.last_log < 0 || t - a.last_log >= a.config.log_period ||
                   a.mode != a.logged_mode || won != a.logged_won;
  if (!due || t < 0) return;
  JsonLine line;
  line.number("t", to_seconds(t)).number("u", proposals_[i]).boolean("won", won);
  if (!a.mode_name.empty()) line.string("mode", a.mode_name);
  else if (a.mode >= 0) line.number("mode", a.mode);
  line.raw("detail", a.instance->record());
  rec->agent_record(i, line.str());
  a.last_log = t;
  a.logged_mode = a.mode;
  a.logged_won = won;
}

void Simulation::on_arbitrate(SimTime t, Recorder* rec) {
  arcmas_arbitration_input in{t, proposals_.data(), proposals_.size(), signals_.data(), signals_.size()};
  arcmas_arbitration_output out{mv_out_.data(), winners_.data(), mv_out_.size()};
  arbiter_->arbitrate(in, out);
  for (std::size_t i = 0; i < mv_out_.size(); ++i)
    if (!std::isfinite(mv_out_[i]))
      throw RunError(fmt::format("{} set {} to a non-finite value at t = {} s", config_.arbiter.plugin,
                                 input_names_[i], to_seconds(t)));
  if (mv_out_ != system_->commands()) {
    system_->set_commands(mv_out_);
    reinit_ = true;
  }
  if (keep_history_) history_.emplace_back(t, mv_out_);

  for (std::size_t i = 0; i < agents_.size(); ++i) {
    Agent& a = agents_[i];
    if (!a.polled) continue;
    a.instance->applied(t, mv_out_[a.mv]);
    a.polled = false;
    if (rec) {
      const int32_t w = winners_[a.mv];
      const bool won = w >= 0 && static_cast<std::size_t>(w) < elements_.size() &&
                       elements_[static_cast<std::size_t>(w)] == a.config.name;
      log_agent(t, i, won, rec);
    }
  }
  if (rec && t >= 0) {
    const bool due = winners_ != logged_winners_ || orchestrator_last_log_ < 0 ||
                     t - orchestrator_last_log_ >= config_.arbiter.log_period;
    if (due) {
      JsonLine line;
      line.number("t", to_seconds(t));
      if (!agents_.empty()) {
        line.begin_object("proposals");
        for (std::size_t i = 0; i < agents_.size(); ++i) line.number(agents_[i].config.name, proposals_[i]);
        line.end_object();
      }
      line.begin_object("mv");
      for (std::size_t i = 0; i < input_names_.size(); ++i) line.number(input_names_[i], mv_out_[i]);
      line.end_object().begin_object("winners");
      for (std::size_t i = 0; i < input_names_.size(); ++i) {
        const int32_t w = winners_[i];
        if (w >= 0 && static_cast<std::size_t>(w) < elements_.size())
          line.string(input_names_[i], elements_[static_cast<std::size_t>(w)]);
        else
          line.null(input_names_[i]);
      }
      line.end_object().raw("detail", arbiter_->record());
      rec->orchestrator_record(line.str());
      logged_winners_ = winners_;
      orchestrator_last_log_ = t;
    }
  }
}

void Simulation::update_columns(SimTime t) {
  double* v = column_values_.data();
  v[0] = to_seconds(t);
  const std::size_t n = state_names_.size();
  for (std::size_t i = 0; i < n; ++i) {
    v[col_states_ + i] = x_[i];
    v[col_meas_ + i] = signals_[i];
  }
  const auto& cmd = system_->commands();
  for (std::size_t i = 0; i < cmd.size(); ++i) v[col_cmd_ + i] = cmd[i];
  for (std::size_t k = 0; k < act_inputs_.size(); ++k)
    v[col_act_ + k] = x_[static_cast<std::size_t>(system_->lag_index(act_inputs_[k]))];
  for (std::size_t j = 0; j < disturbance_names_.size(); ++j)
    v[col_dist_ + j] = signals_[first_disturbance_signal_ + j];
  for (std::size_t k = 0; k < schedule_names_.size(); ++k)
    v[col_sched_ + k] = signals_[first_schedule_signal_ + k];
}

void Simulation::on_metrics(SimTime t) {
  update_columns(t);
  SampleView s{t, to_seconds(config_.sample_period), column_values_.data(), winners_.data(), modes_.data()};
  metrics_->sample(s);
}

void Simulation::on_record(SimTime, Recorder* rec) {
  // on_metrics ran at this instant already (same grid, earlier order).
  rec->trajectory_row(column_values_.data(), winners_.data());
}

RunStats Simulation::run(Recorder* rec, const std::atomic<bool>* stop, const ProgressFn& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  const SimTime start = -config_.warmup;
  const SimTime end = config_.duration;
  EventQueue q;
  std::vector<SimTime> breaks;
  for (const auto& p : disturbance_profiles_)
    for (SimTime b : p->breakpoints(end)) breaks.push_back(b);
  for (const auto& p : schedule_profiles_)
    for (SimTime b : p->breakpoints(end)) breaks.push_back(b);
  std::sort(breaks.begin(), breaks.end());
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
  for (SimTime b : breaks) q.push(b, Phase::kDisturbance, 0, kBreakpoint, 0);
  q.push_periodic(start, config_.sample_period, Phase::kMeasurement, 0, kSample, 0);
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    q.push_periodic(start, agents_[i].config.period, Phase::kOperator, static_cast<int>(i), kPoll,
                    static_cast<int>(i));
  }
  q.push_periodic(start, config_.arbiter.period, Phase::kOrchestrator, 0, kArbitrate, 0);
  q.push_periodic(0, config_.sample_period, Phase::kRecord, 0, kMetrics, 0);
  if (rec) q.push_periodic(0, config_.record_period, Phase::kRecord, 1, kRecord, 0);

  if (rec) {
    std::vector<std::string> header = columns_;
    for (const auto& mv : input_names_) header.push_back(mv + "_winner");
    rec->begin_trajectory(header, input_names_.size(), elements_);
    std::vector<std::string> names;
    for (const auto& a : agents_) names.push_back(a.config.name);
    rec->begin_agents(names);
  }

  // Integrators start at the applied MV (the back-calculation equilibrium).
  for (auto& a : agents_) a.instance->applied(start, initial_commands_[a.mv]);
  system_->refresh_disturbances(start);
  integrator_ = Integrator::create(config_.solver, *system_, to_seconds(start), x_.data());
  reinit_ = false;

  RunStats stats;
  SimTime t = start;
  long since_check = 0;
  bool polled_now = false;
  auto last_progress = wall_start;
  while (!q.empty() && q.next_time() < end) {
    t = q.next_time();
    while (!q.empty() && q.next_time() == t) {
      Event e = q.pop();
      switch (e.kind) {
        case kBreakpoint: on_breakpoint(t); break;
        case kSample: on_sample(t); ++stats.samples; break;
        case kPoll: {
          polled_now = true;
          // Concurrent agents due now are polled together; they come out of
          // the queue one after another (same time and phase).
          std::vector<std::size_t> batch{static_cast<std::size_t>(e.target)};
          while (agents_[batch.front()].concurrent && !q.empty() && q.next_time() == t &&
                 q.peek().kind == kPoll && agents_[static_cast<std::size_t>(q.peek().target)].concurrent)
            batch.push_back(static_cast<std::size_t>(q.pop().target));
          on_polls(t, batch);
          break;
        }
        case kArbitrate: on_arbitrate(t, rec); break;
        case kMetrics: on_metrics(t); break;
        case kRecord: on_record(t, rec); break;
        default: break;
      }
    }
    const SimTime next = q.empty() ? end : std::min(q.next_time(), end);
    if (reinit_) {
      integrator_->reinit(to_seconds(t), x_.data());
      reinit_ = false;
    }
    integrator_->advance(to_seconds(next), x_.data());
    // Look at the stop flag and the writers' clocks every few hundred steps,
    // and after every poll (an LLM poll can take seconds of wall time).
    if (++since_check >= 256 || polled_now) {
      since_check = 0;
      polled_now = false;
      if (stop && stop->load()) throw RunError(fmt::format("interrupted at t = {} s", to_seconds(next)));
      if (rec) rec->tick();
      const auto now = std::chrono::steady_clock::now();
      if (progress && now - last_progress >= std::chrono::seconds(1)) {
        progress(next, end);
        last_progress = now;
      }
    }
  }
  if (rec) rec->flush();
  router_->flush();
  stats.solver = integrator_->stats();
  stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return stats;
}

SolverStats Simulation::replay_integrator_only() {
  // Same grid and the same command sequence, none of the agents or outputs.
  const SimTime start = -config_.warmup, end = config_.duration;
  std::vector<double> x = steady_state();
  system_->set_commands(initial_commands_);
  system_->refresh_disturbances(start);
  auto integ = Integrator::create(config_.solver, *system_, to_seconds(start), x.data());
  std::vector<SimTime> breaks;
  for (const auto& p : disturbance_profiles_)
    for (SimTime b : p->breakpoints(end)) breaks.push_back(b);
  std::sort(breaks.begin(), breaks.end());
  std::size_t bi = 0, hi = 0;
  for (SimTime t = start; t < end; t += config_.sample_period) {
    bool reinit = false;
    while (bi < breaks.size() && breaks[bi] <= t) {
      if (breaks[bi] == t) {
        system_->refresh_disturbances(t);
        reinit = true;
      }
      ++bi;
    }
    while (hi < history_.size() && history_[hi].first <= t) {
      if (history_[hi].second != system_->commands()) {
        system_->set_commands(history_[hi].second);
        reinit = true;
      }
      ++hi;
    }
    if (reinit) integ->reinit(to_seconds(t), x.data());
    integ->advance(to_seconds(std::min(t + config_.sample_period, end)), x.data());
  }
  return integ->stats();
}

}  // namespace arcmas
