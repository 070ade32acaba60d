/**
 * @file trend_bias.hpp
 * @brief smart_chain's trend anticipation and its guards: a bias on each
 *        declared agent's proposal, in the agent's binding direction, while
 *        its CV moves toward the agent's constraint.
 *
 * See README.md for the rule and its units. In short, for an agent declared
 * under trend.agents, on every arbitration:
 *   r    = least-squares slope of the measured CV over trend.window [unit/s]
 *   near = (side lower: y <= sp + band) or (side upper: y >= sp - band)
 *   toward = (side lower: r < 0) or (side upper: r > 0)
 *   bias = near and toward ? min(k * max(|r| - d, 0) * full_scale / band, max_bias) : 0
 * with k the gain of the agent's CV (a look-ahead time in seconds) and d
 * its rate deadband (0 unless declared), added
 * to a MAX-stage agent's proposal and subtracted from a MIN-stage agent's.
 * A guard then zeroes any bias that moves its MV in the forbidden direction
 * while its signal is past its threshold; no gain or tunable reaches it.
 */
#pragma once

#include <string>
#include <vector>

#include "arcmas/plugin.hpp"
#include "cv_rate.hpp"
#include "selector_network.hpp"

namespace arcmas::plugins {

class TrendBias {
 public:
  /** The gain of one CV, a tunable. */
  struct Gain {
    std::string cv;    ///< the signal the gain is keyed by
    std::string name;  ///< the tunable's name
    double value;      ///< look-ahead time [s]
    double deadband;   ///< rates up to this [unit/s] count as none
  };

  /** Parse @p params' optional "trend" and "guards" for @p network. */
  TrendBias(const sdk::Params& params, const sdk::Context& context, const SelectorNetwork& network);

  /** Take in this arbitration's signals and compute every agent's bias. */
  void update(const double* signals);
  /** Per agent (proposal order): the bias of the last update [MV units]. */
  const std::vector<double>& bias() const { return bias_; }
  /** Per agent: whether a guard zeroed its bias at the last update. */
  const std::vector<char>& guarded() const { return guarded_; }
  /** Whether any bias of the last update is non-zero. */
  bool active() const { return active_; }

  std::vector<Gain>& gains() { return gains_; }
  const std::vector<Gain>& gains() const { return gains_; }
  /** The largest look-ahead a supervisor may set [s]; the smallest is 0. */
  static constexpr double kMaxGain = 500.0;

 private:
  struct Agent {
    std::size_t agent;  // proposal index
    std::size_t gain;   // index into gains_
    std::size_t cv;     // signal index of the CV
    bool lower;         // side: the constraint is a lower bound
    bool sp_constant;
    double sp;              // constant setpoint
    std::size_t sp_signal;  // or its signal index
    double band;            // [CV unit]
    double sign;            // +1 in a MAX stage, -1 in a MIN stage
    std::size_t mv;
  };
  struct Guard {
    std::size_t signal;
    bool below;  // active while signal < threshold (else signal > threshold)
    double threshold;
    std::size_t mv;
    double forbidden;  // +1: no push that raises the MV; -1: none that lowers it
  };

  std::vector<Gain> gains_;
  std::vector<std::size_t> gain_signals_;  // per gain: the CV's signal index
  std::vector<CvRate> rates_;              // per gain: the CV's rate
  std::vector<Agent> agents_;
  std::vector<Guard> guards_;
  double full_scale_{100.0};
  double max_bias_{0.0};
  std::vector<double> bias_;
  std::vector<char> guarded_;
  bool active_{false};
};

}  // namespace arcmas::plugins
