#include "design/simc.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include <fmt/format.h>

namespace arcmas::design {

namespace {

// "120", "120 s", "2 min", "1 h" -> seconds; NaN when the text is none of these.
double seconds_of(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (end == begin) return std::nan("");
  std::string unit(end);
  unit.erase(0, unit.find_first_not_of(' '));
  unit.erase(unit.find_last_not_of(' ') + 1);
  if (unit.empty() || unit == "s") return value;
  if (unit == "min") return value * 60.0;
  if (unit == "h") return value * 3600.0;
  return std::nan("");
}

}  // namespace

TauCRule TauCRule::parse(const std::string& text) {
  if (text == "paper") return {Kind::paper, 0.0};
  if (text == "skogestad") return {Kind::skogestad, 0.0};
  const double s = seconds_of(text);
  if (!(s > 0) || !std::isfinite(s))
    throw std::invalid_argument("tau_c rule: expected 'paper', 'skogestad' or a duration > 0 (e.g. 120 s), got '" +
                                text + "'");
  return {Kind::fixed, s};
}

std::string TauCRule::text() const {
  switch (kind) {
    case Kind::paper:
      return "paper";
    case Kind::skogestad:
      return "skogestad";
    case Kind::fixed:
      return fmt::format("{} s", seconds);
  }
  return "";
}

double tau_c_of(const Fopdt& m, const TauCRule& rule) {
  switch (rule.kind) {
    case TauCRule::Kind::paper: {
      const double tc = 0.6 * m.tau - m.theta;
      if (!(tc > 0))
        throw std::invalid_argument(fmt::format(
            "the paper's rule (tau_c + theta = 0.6 tau) leaves no tau_c > 0 for tau = {} s, theta = {} s", m.tau,
            m.theta));
      return tc;
    }
    case TauCRule::Kind::skogestad:
      if (!(m.theta > 0))
        throw std::invalid_argument("the Skogestad rule (tau_c = theta) needs a dead time > 0; give tau_c in seconds");
      return m.theta;
    case TauCRule::Kind::fixed:
      if (!(rule.seconds > 0)) throw std::invalid_argument("tau_c must be > 0 s");
      return rule.seconds;
  }
  throw std::invalid_argument("unknown tau_c rule");
}

PiSettings simc(const Fopdt& m, const TauCRule& rule) {
  if (!(m.Kp != 0.0) || !std::isfinite(m.Kp))
    throw std::invalid_argument(fmt::format("SIMC: the gain Kp must be finite and nonzero, got {}", m.Kp));
  if (!(m.tau > 0) || !std::isfinite(m.tau))
    throw std::invalid_argument(fmt::format("SIMC: the time constant tau must be > 0 s, got {}", m.tau));
  if (!(m.theta >= 0) || !std::isfinite(m.theta))
    throw std::invalid_argument(fmt::format("SIMC: the dead time theta must be >= 0 s, got {}", m.theta));
  PiSettings pi;
  pi.tau_c = tau_c_of(m, rule);
  const double closed = pi.tau_c + m.theta;
  pi.Kc = m.tau / (m.Kp * closed);
  pi.Ti = std::min(m.tau, 4.0 * closed);
  return pi;
}

}  // namespace arcmas::design
