#include "sim/arbitration_tier.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

ArbitrationTier::ArbitrationTier(ArbitrationParts parts, RunState& state, Recorder* recorder, CommandHistory* history)
    : in_(std::move(parts)),
      s_(state),
      history_(history),
      calls_llm_(in_.arbiter->is_controller() && in_.router && !in_.router->empty()) {
  if (!recorder) return;
  std::vector<std::string> names;
  for (const auto& agent : *in_.agents) names.push_back(agent.config.name);
  recorder->begin_agents(names);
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
  return std::make_unique<ArbitrationTier>(std::move(in), s.state, s.recorder, s.history);
}

}  // namespace arcmas
