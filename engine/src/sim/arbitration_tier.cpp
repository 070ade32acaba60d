#include "sim/arbitration_tier.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "base/errors.hpp"
#include "output/log.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

ArbitrationTier::ArbitrationTier(ArbitrationParts parts, RunState& state, Recorder* recorder, CommandHistory* history)
    : in_(std::move(parts)),
      s_(state),
      history_(history),
      calls_llm_(in_.arbiter->is_controller() && in_.router && !in_.router->empty()),
      outside_(in_.mvs.size(), 0),
      outside_now_(in_.mvs.size(), 0) {
  s_.tied.assign(in_.mvs.size(), kTiedNone);
  s_.at_bound.assign(in_.mvs.size(), 0);
  if (!recorder) return;
  std::vector<std::string> names;
  for (const auto& agent : *in_.agents) names.push_back(agent.config.name);
  recorder->begin_agents(names);
  // Lines nobody keeps are not built (metrics-only outputs).
  if (recorder->keeps_logs())
    log_ = std::make_unique<RunLog>(*in_.agents, in_.mvs, in_.elements, *in_.arbiter, in_.log_period, s_, *recorder);
  if (in_.arbiter->logs_steps()) recorder->begin_controller();
}

void ArbitrationTier::schedule(EventQueue& queue, int kind, SimTime start, SimTime) {
  queue.push_periodic(start, in_.period, Phase::kOrchestrator, 0, kind, 0);
}

void ArbitrationTier::arbitrate(SimTime t) {
  arcmas_arbitration_input in{t, s_.proposals.data(), s_.proposals.size(), s_.signals.data(), s_.signals.size()};
  arcmas_arbitration_output out{s_.mv.data(), s_.winners.data(), s_.mv.size()};
  // A controller may ask an LLM; its calls get a window of their own.
  std::optional<LlmRouter::Window> window;
  if (calls_llm_) window.emplace(*in_.router, t);
  in_.arbiter->arbitrate(in, out);
  if (window) window->close();
  in_.arbiter->conditioned(s_.conditioned.data(), s_.conditioned.size());
}

void ArbitrationTier::handle(const Event& event, EventQueue&) {
  const SimTime t = event.t_us;
  arbitrate(t);
  for (std::size_t i = 0; i < s_.mv.size(); ++i)
    if (!std::isfinite(s_.mv[i]))
      throw RunError(fmt::format("{} set {} to a non-finite value at t = {} s", in_.arbiter_name,
                                 in_.mvs[i], to_seconds(t)));
  if (!in_.conditioning.empty()) in_.conditioning.apply(s_.mv.data(), s_.conditioned.data());
  // What the plant gets is what the trajectory, the history, the logs and
  // the agents' back-calculation see: the command within the plant's range.
  enforce_range(t);
  mark_bounds();
  if (s_.mv != in_.system->commands()) {
    in_.system->set_commands(s_.mv);
    s_.reinit = true;
  }
  if (history_) history_->add(t, s_.mv.data());

  for (std::size_t i = 0; i < in_.agents->size(); ++i) {
    if (!s_.polled[i]) continue;
    const AgentSlot& a = (*in_.agents)[i];
    a.instance->applied(t, s_.mv[a.mv]);
    s_.polled[i] = 0;
    if (log_) {
      const int32_t w = s_.winners[a.mv];
      const bool won = w >= 0 && static_cast<std::size_t>(w) < in_.elements.size() &&
                       in_.elements[static_cast<std::size_t>(w)] == a.config.name;
      log_->agent(t, i, won);
    }
  }
  if (log_) {
    log_->orchestrator(t);
    if (in_.arbiter->log_step()) log_->controller(t);
  }
}

void ArbitrationTier::enforce_range(SimTime t) {
  for (std::size_t m = 0; m < in_.bounds.size() && m < s_.mv.size(); ++m) {
    const auto& range = in_.bounds[m].range;
    if (!range) continue;
    double& u = s_.mv[m];
    const double clipped = std::clamp(u, range->first, range->second);
    if (clipped == u) {
      if (outside_now_[m])
        host_logger().info("t = {} s: {} is back within its range {} to {}", to_seconds(t), in_.mvs[m],
                           range->first, range->second);
      outside_now_[m] = 0;
      continue;
    }
    ++outside_[m];
    if (!outside_now_[m])
      host_logger().warn(
          "t = {} s: {} set {} to {}, outside the plant's range {} to {}; the plant gets {} (counted in "
          "mv_outside_range_{}; no further warning until it is back inside)",
          to_seconds(t), in_.arbiter_name, in_.mvs[m], u, range->first, range->second, clipped, in_.mvs[m]);
    outside_now_[m] = 1;
    u = clipped;
  }
}

void ArbitrationTier::mark_bounds() {
  for (std::size_t m = 0; m < s_.mv.size(); ++m) {
    int32_t tied = kTiedNone;
    char at = 0;
    if (m < in_.bounds.size()) {
      const MvBounds& b = in_.bounds[m];
      const int32_t w = s_.winners[m];
      if (w >= 0 && m < in_.sources.size() && static_cast<std::size_t>(w) < in_.sources[m].size()) {
        const RequestSource& src = in_.sources[m][static_cast<std::size_t>(w)];
        std::optional<double> request;
        switch (src.kind) {
          case RequestSource::Kind::agent: request = s_.proposals[src.index]; break;
          case RequestSource::Kind::signal: request = s_.signals[src.index]; break;
          case RequestSource::Kind::constant: request = src.value; break;
          case RequestSource::Kind::none: break;
        }
        if (request) tied = tied_bound(b, *request);
      }
      at = tied_bound(b, s_.mv[m]) != kTiedNone;
    }
    s_.tied[m] = tied;
    s_.at_bound[m] = at;
  }
}

std::vector<TierCounter> ArbitrationTier::counters() const {
  std::vector<TierCounter> out;
  for (std::size_t m = 0; m < in_.bounds.size() && m < in_.mvs.size(); ++m)
    if (in_.bounds[m].range) out.emplace_back("mv_outside_range_" + in_.mvs[m], static_cast<double>(outside_[m]));
  return out;
}

std::unique_ptr<Tier> make_arbitration_tier(const TierSetting& s) {
  Assembly& a = s.assembly;
  ArbitrationParts in;
  in.period = a.config.arbiter.period;
  in.log_period = a.config.arbiter.log_period;
  in.arbiter_name = a.config.arbiter.plugin;
  in.arbiter = a.arbiter.get();
  in.router = a.router.get();
  in.system = a.system.get();
  in.agents = &a.agents;
  in.mvs = a.input_names;
  in.elements = a.elements;
  in.conditioning = a.command_conditioning;
  in.bounds = a.mv_bounds;
  in.sources = a.request_sources;
  return std::make_unique<ArbitrationTier>(std::move(in), s.state, s.recorder, s.history);
}

}  // namespace arcmas
