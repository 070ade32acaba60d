/**
 * @file dwell_rule.hpp
 * @brief smart_chain's choice at MIN/MAX stages: the plain selection, except
 *        that the agent that last won a stage keeps it for `dwell` while its
 *        proposal still binds.
 *
 * Per stage, the holder is the member that last won the plain selection
 * (the raw winner) and t_b the last time it did. At an arbitration at t with
 * stage input x (the running value) and raw winner r:
 *   the holder h keeps the stage, the stage passing h's proposal p_h, when
 *     t - t_b < dwell, r is not h, and p_h is beyond x in the stage's
 *     direction (p_h < x for min, p_h > x for max);
 *     or, when no member binds (r passes x) and a hold band is set (our
 *     reading), p_h is less than the band short of x;
 *   except (our reading, not the paper's) when a takeover margin is set and
 *     r is a member whose proposal lies more than the margin beyond p_h.
 *   Otherwise the stage passes the plain selection, and a member that wins
 *   it becomes the holder with t_b = t.
 * So the stage's output is always the input or a member's proposal; when a
 * member binds, a binding member wins; a hold on the wrong side of the
 * input is at most the band from it. With dwell = 0 this is the plain
 * selection.
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "arcmas/time.hpp"
#include "selector_network.hpp"

namespace arcmas::plugins {

class DwellRule : public SelectorNetwork::StageRule {
 public:
  /** A stage where the holder kept the stage over the raw winner. */
  struct Hold {
    std::size_t mv;
    std::size_t stage;
    int holder;     ///< element
    int raw;        ///< element of the plain selection
    double u_held;  ///< the holder's proposal, passed on
    double u_raw;   ///< the plain selection's value
  };

  /** @p margin: the takeover margin [MV units], none if empty; @p band:
   *  the hold band [MV units], 0 for none. */
  DwellRule(const SelectorNetwork& network, std::optional<double> margin, double band);

  void set_dwell(SimTime dwell_us) { dwell_us_ = dwell_us; }
  /** Start an evaluation at @p t_us. */
  void begin(SimTime t_us) {
    t_us_ = t_us;
    holds_.clear();
  }
  SelectorNetwork::Selection select(std::size_t mv, std::size_t stage, const SelectorNetwork::Stage& s,
                                    SelectorNetwork::Selection in, const double* proposals) override;
  /** The holds of the evaluation since begin(). */
  const std::vector<Hold>& holds() const { return holds_; }

 private:
  struct State {
    int holder{-1};  // element
    std::size_t source{0};
    SimTime won_at{0};
  };
  std::vector<std::vector<State>> state_;  // per MV, per stage
  std::optional<double> margin_;
  double band_;
  SimTime dwell_us_{0};
  SimTime t_us_{0};
  std::vector<Hold> holds_;
};

}  // namespace arcmas::plugins
