#include "sim/operator_tier.hpp"

#include <cmath>
#include <functional>
#include <optional>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

void OperatorTier::schedule(EventQueue& queue, int kind, SimTime start, SimTime) {
  kind_ = kind;
  for (std::size_t i = 0; i < agents_.size(); ++i)
    queue.push_periodic(start, agents_[i].config.period, Phase::kOperator, static_cast<int>(i), kind,
                        static_cast<int>(i));
}

void OperatorTier::poll(SimTime t, std::size_t i) {
  const AgentSlot& a = agents_[i];
  arcmas_observation obs{t, s_.signals.data(), s_.signals.size()};
  arcmas_proposal p = a.instance->propose(obs);
  if (!std::isfinite(p.u))
    throw RunError(fmt::format("agent '{}' proposed a non-finite value at t = {} s", a.config.name,
                               to_seconds(t)));
  s_.proposals[i] = p.u;
  s_.modes[i] = p.mode;
  s_.mode_names[i] = p.mode_name ? p.mode_name : "";  // copied: valid only until the next call
  s_.polled[i] = 1;
  s_.proposed[i] = 1;
}

void OperatorTier::handle(const Event& event, EventQueue& queue) {
  const SimTime t = event.t_us;
  // Concurrent agents due now come out of the queue one after another
  // (same time and phase); take them together.
  std::vector<std::size_t> batch{static_cast<std::size_t>(event.target)};
  const auto concurrent = [&](int agent) { return agents_[static_cast<std::size_t>(agent)].concurrent; };
  while (concurrent(event.target) && !queue.empty() && queue.next_time() == t && queue.peek().kind == kind_ &&
         concurrent(queue.peek().target))
    batch.push_back(static_cast<std::size_t>(queue.pop().target));

  // The cassette gets this poll's calls even if an agent throws.
  std::optional<LlmRouter::Window> window;
  if (may_block()) window.emplace(router_, t);
  // Only polls that may wait on I/O pay for a thread, all of them handed
  // over at once; the others run here, in declaration order, before them.
  std::vector<std::function<void()>> jobs;
  for (std::size_t i : batch) {
    if (pool_ && agents_[i].pooled)
      jobs.emplace_back([this, t, i] { poll(t, i); });
    else
      poll(t, i);
  }
  if (jobs.size() == 1) {
    jobs.front()();
  } else if (!jobs.empty()) {
    for (auto& e : pool_->run(jobs))
      if (e) std::rethrow_exception(e);
  }
  if (window) window->close();
}

std::unique_ptr<Tier> make_operator_tier(const TierSetting& s) {
  Assembly& a = s.assembly;
  return std::make_unique<OperatorTier>(a.agents, *a.router, a.pool.get(), s.state);
}

}  // namespace arcmas
