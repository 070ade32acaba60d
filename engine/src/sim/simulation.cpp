// The discrete-event loop of a run and what happens at each kind of event.
#include "sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "config/config_error.hpp"
#include "output/json_line.hpp"
#include "plant/noise.hpp"

namespace arcmas {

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
