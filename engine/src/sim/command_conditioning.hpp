// The host's conditioning of a controller's commands (the architecture's
// controller.conditioning): per MV, a clip to [lo, hi] and then a move limit
// against the value applied at the previous step. An orchestrator does its
// own (its network's clip and rate_limit stages); both use sdk::MoveLimit.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/toolkit/move_limit.hpp"
#include "config/run_config.hpp"

namespace arcmas {

class CommandConditioning {
 public:
  CommandConditioning() = default;
  /** @p mvs: the plant's inputs, in arbitration order; @p initial: the
   *  commands at t = 0 (the first move is limited against them);
   *  @p period_s: the controller's period; @p clip_element and
   *  @p rate_element: the element indices reported when each acts.
   *  ConfigError (located) on an unknown MV. */
  CommandConditioning(Document& doc, const std::vector<MvConditioning>& spec, const std::vector<std::string>& mvs,
                      const std::vector<double>& initial, double period_s, int32_t clip_element,
                      int32_t rate_element);

  bool empty() const { return !uses_clip_ && !uses_rate_limit_; }
  bool uses_clip() const { return uses_clip_; }
  bool uses_rate_limit() const { return uses_rate_limit_; }

  /** Condition @p mv in place; where a stage changed a value, set that
   *  MV's @p conditioned to its element. */
  void apply(double* mv, int32_t* conditioned);

 private:
  struct PerMv {
    std::optional<std::pair<double, double>> clip;
    std::optional<sdk::MoveLimit> limit;
  };
  std::vector<PerMv> per_mv_;
  std::vector<double> last_;
  int32_t clip_element_{-1}, rate_element_{-1};
  bool uses_clip_{false}, uses_rate_limit_{false};
};

}  // namespace arcmas
