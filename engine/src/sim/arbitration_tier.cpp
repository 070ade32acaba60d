#include "sim/arbitration_tier.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

ArbitrationTier::ArbitrationTier(Assembly& assembly, RunState& state, Recorder* recorder, CommandHistory* history)
    : a_(assembly),
      s_(state),
      history_(history),
      conditioning_(assembly.command_conditioning),
      calls_llm_(assembly.arbiter->is_controller() && !assembly.router->empty()) {
  if (!recorder) return;
  std::vector<std::string> names;
  for (const auto& agent : a_.agents) names.push_back(agent.config.name);
  recorder->begin_agents(names);
  log_ = std::make_unique<RunLog>(a_, s_, *recorder);
  if (a_.arbiter->logs_steps()) recorder->begin_controller();
}

void ArbitrationTier::schedule(EventQueue& queue, int kind, SimTime start, SimTime) {
  queue.push_periodic(start, a_.config.arbiter.period, Phase::kOrchestrator, 0, kind, 0);
}

void ArbitrationTier::arbitrate(SimTime t) {
  arcmas_arbitration_input in{t, s_.proposals.data(), s_.proposals.size(), s_.signals.data(), s_.signals.size()};
  arcmas_arbitration_output out{s_.mv.data(), s_.winners.data(), s_.mv.size()};
  // A controller may ask an LLM; its calls get a window of their own.
  std::optional<LlmRouter::Window> window;
  if (calls_llm_) window.emplace(*a_.router, t);
  a_.arbiter->arbitrate(in, out);
  if (window) window->close();
  a_.arbiter->conditioned(s_.conditioned.data(), s_.conditioned.size());
}

void ArbitrationTier::handle(const Event& event, EventQueue&) {
  const SimTime t = event.t_us;
  arbitrate(t);
  for (std::size_t i = 0; i < s_.mv.size(); ++i)
    if (!std::isfinite(s_.mv[i]))
      throw RunError(fmt::format("{} set {} to a non-finite value at t = {} s", a_.config.arbiter.plugin,
                                 a_.input_names[i], to_seconds(t)));
  if (!conditioning_.empty()) conditioning_.apply(s_.mv.data(), s_.conditioned.data());
  if (s_.mv != a_.system->commands()) {
    a_.system->set_commands(s_.mv);
    s_.reinit = true;
  }
  if (history_) history_->add(t, s_.mv.data());

  for (std::size_t i = 0; i < a_.agents.size(); ++i) {
    if (!s_.polled[i]) continue;
    const AgentSlot& a = a_.agents[i];
    a.instance->applied(t, s_.mv[a.mv]);
    s_.polled[i] = 0;
    if (log_) {
      const int32_t w = s_.winners[a.mv];
      const bool won = w >= 0 && static_cast<std::size_t>(w) < a_.elements.size() &&
                       a_.elements[static_cast<std::size_t>(w)] == a.config.name;
      log_->agent(t, i, won);
    }
  }
  if (log_) {
    log_->orchestrator(t);
    if (a_.arbiter->log_step()) log_->controller(t);
  }
}

std::unique_ptr<Tier> make_arbitration_tier(const TierSetting& s) {
  return std::make_unique<ArbitrationTier>(s.assembly, s.state, s.recorder, s.history);
}

}  // namespace arcmas
