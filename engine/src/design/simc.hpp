// SIMC PI settings for a first-order-plus-dead-time loop (Skogestad's rules):
//   Kc = tau / (Kp (tau_c + theta)),   Ti = min(tau, 4 (tau_c + theta)).
// The closed-loop time constant tau_c comes from one of three rules:
//   paper       tau_c + theta = 0.6 tau (the paper's tuning: mildly aggressive)
//   skogestad   tau_c = theta           (Skogestad's default for "tight" control)
//   fixed       tau_c = a number of seconds the user gives
// Units: Kp in CV unit per MV unit, tau and theta in seconds; Kc comes out in
// MV unit per CV unit, with Kp's sign (a loop whose CV falls as its MV rises
// gets a negative gain).
#pragma once

#include <string>

namespace arcmas::design {

/** A first-order-plus-dead-time model of one (MV, CV) pair. */
struct Fopdt {
  double Kp{0.0};     ///< steady-state gain [CV unit / MV unit], nonzero
  double tau{0.0};    ///< time constant [s], > 0
  double theta{0.0};  ///< (effective) dead time [s], >= 0
};

/** How tau_c is chosen. */
struct TauCRule {
  enum class Kind { paper, skogestad, fixed };
  Kind kind{Kind::paper};
  double seconds{0.0};  ///< tau_c for Kind::fixed, > 0

  /** "paper", "skogestad" or a positive number of seconds ("120", "120 s",
   *  "2 min"); std::invalid_argument names what was expected otherwise. */
  static TauCRule parse(const std::string& text);
  /** The rule as the parse accepts it back ("paper", "skogestad", "120 s"). */
  std::string text() const;
};

/** PI settings and the tau_c they came from. */
struct PiSettings {
  double Kc{0.0};     ///< proportional gain [MV unit / CV unit]
  double Ti{0.0};     ///< integral time [s]
  double tau_c{0.0};  ///< the closed-loop time constant used [s]
};

/** tau_c for @p model under @p rule; std::invalid_argument where the rule
 *  leaves none (the paper's rule with theta >= 0.6 tau, or the Skogestad
 *  rule with theta = 0, which would ask for infinite gain). */
double tau_c_of(const Fopdt& model, const TauCRule& rule);

/** SIMC settings; std::invalid_argument on a model that has none (Kp = 0 or
 *  not finite, tau <= 0, theta < 0) or on a rule that leaves no tau_c. */
PiSettings simc(const Fopdt& model, const TauCRule& rule);

}  // namespace arcmas::design
