/**
 * @file rule_law.hpp
 * @brief The banded rule law of a constraint-defending operator agent, with
 *        the optional integral memory ("Lever B") and the slew limit.
 *
 * Both the "rule" operator and the "llm" operator compile this header, so
 * the rule proposal, the recommended mode and the integral term that the
 * LLM agent falls back to or adds are the very same floating-point
 * operations in both plugins. Keep the order of the expressions when you
 * edit them, or the two plugins stop agreeing bit for bit.
 *
 * Per poll, with dt the poll period:
 *   v     = y - SP (upper constraint)  or  SP - y (lower)   positive = unsafe
 *   mode  = IDLE if v < -PB/2, SATURATED if v > PB/2, ACTIVE otherwise
 *   alpha = clip((v + PB/2)/PB, 0, 1),  u_A = u_idle + alpha*(u_saturate - u_idle)
 *   The band's place (rule operator only): with f = band_offset, the
 *           fraction of the band on the safe side of the setpoint, mode and
 *           alpha read v_band = v + (f - 1/2) PB, so the band runs from
 *           v = -f PB to v = (1 - f) PB. f = 1/2 (the default) is the
 *           centred band above, operation for operation; f = 0 puts the
 *           whole band on the unsafe side (u_idle at the setpoint, the
 *           droop of a bare proportional controller), f = 1 the whole band
 *           on the safe side (u_saturate at the setpoint).
 *   u_prev = the proposal the agent sent at its previous poll, after the
 *            guard, the slew clamp and the clip (note_sent); before the
 *            first poll, the agent's own u_idle. The paper writes the
 *            same u_prev in the slew clamp and in the hold, so both use it.
 *   The first request: an agent that has not yet proposed has asked
 *   nothing of its MV, which is what u_idle means (so Lever B's hold and an
 *   LLM agent's "previous request" see u_idle), and its first request is
 *   not slewed: the slew limits how fast a request changes, and the first
 *   one changes nothing yet. An agent idle at t = 0 thus requests u_idle
 *   at once and never caps (or props up) the MV through the selection;
 *   one already active at t = 0 asks its banded value at once. (Slewed
 *   from the MV applied at the start, an idle upper-limit guard on an MV
 *   that starts at 0 held the MV near 0 and let it rise only at
 *   rate_max, whatever the MV's own loop asked.)
 *   Lever B: e_int is held while v > 0 and u_prev is at u_saturate
 *            (conditional integration: an agent already sending all it
 *            may send gains nothing from more integral); otherwise
 *            e_int = max(0, e_int + dt*v). The term is
 *            u_extra = clip(K_i*e_int, -span, span), K_i = (u_sat - u_idle)/(PB*Ti).
 *   u     = clip(u_target + u_extra, u_min, u_max), slewed to within
 *           rate_max/100*span*dt/60 of u_prev, clipped to [u_min, u_max] again.
 *   Lever C (rule operator only, off unless hysteresis h > 0): mode and
 *           alpha read v_band through a play, where v_band starts at the
 *           first (offset) v and is then clip(v_band_prev, v' - h, v' + h),
 *           v' = v + (f - 1/2) PB.
 * [u_min, u_max] is the MV's range as the plant's describe() gives it
 * (0..100 % for the barn's actuators) and span = u_max - u_min; u_idle,
 * u_saturate and u_extra are in the MV's unit, rate_max in % of the span
 * per minute.
 * The slew and the hold look at the agent's own last proposal, not at the
 * MV the selection applied: an agent that loses the selection walks its
 * proposal to u_saturate at the slew rate and is then held there, instead
 * of trailing the applied MV one step away and integrating for as long as
 * it loses (which winds the term up to its +-span clip).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "arcmas/toolkit/band_mode.hpp"
#include "arcmas/context.hpp"
#include "arcmas/params.hpp"
#include "arcmas/toolkit/signal_value.hpp"
#include "arcmas/time.hpp"

namespace arcmas::plugins::rule {

// The regimes and the violation are the SDK's (arcmas/toolkit/band_mode.hpp),
// shared with the engine's mode_flips metric.
using sdk::band::Constraint;
using sdk::band::kActive;
using sdk::band::kIdle;
using sdk::band::kSaturated;
using sdk::band::mode_code;
using sdk::band::mode_letter;
using sdk::band::mode_name;
using sdk::band::mode_of;
using sdk::band::violation;

inline double clip(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

/** Position of @p v across the band: 0 at -PB/2, 1 at +PB/2. */
inline double alpha_of(double v, double pb) { return clip((v + pb / 2.0) / pb, 0.0, 1.0); }

/** The numbers that define the law for one agent. */
struct Settings {
  Constraint constraint{Constraint::lower};
  double u_min{0.0};  ///< the MV's range [MV unit], from the plant
  double u_max{100.0};
  double u_idle{0.0};        ///< request when the constraint is met with margin [MV unit]
  double u_saturate{100.0};  ///< strongest request [MV unit]
  double pb{1.0};            ///< proportional band [CV units], > 0
  double rate_max{10.0};     ///< slew limit [% of the MV's span per minute], > 0
  bool lever_b{false};       ///< integral memory on
  double Ti{0.0};            ///< Lever-B integral time [s], > 0 when lever_b
  double dt{0.0};            ///< poll period [s], > 0
  /** Lever C for the rule operator: the width of a play (backlash) on v
   *  [CV units], 0 = off. See Law::poll. */
  double hysteresis{0.0};
  /** The fraction of the band on the safe side of the setpoint, 0..1; 0.5
   *  centres the band on it. Rule operator only; see Law::poll. */
  double band_offset{0.5};

  /** The band reads a v_band other than v itself (and records show it). */
  bool shifts_v() const { return hysteresis > 0.0 || band_offset != 0.5; }
};

/** What one poll computed before the MV-side shaping. */
struct Step {
  double y{0.0};
  double sp{0.0};
  double v{0.0};
  double v_band{0.0};   ///< the v the centred band reads: v itself, or v offset by the band's place and through the play (Lever C)
  int mode{kIdle};
  double alpha{0.0};
  double u_A{0.0};      ///< the banded request, before u_extra and the slew
  double e_int{0.0};    ///< Lever-B integral after this poll [CV units * s]
  double u_extra{0.0};  ///< Lever-B term added to every request [MV unit]
};

/** What a constraint defender says of itself in its describe(), for a host
 *  that checks its place in a selector chain: the side it defends, its
 *  u_idle and u_saturate, and the range every request lies in, from u_idle
 *  to u_saturate, or with Lever B on to the end of the MV's range beyond
 *  u_saturate (the integral term pushes past it). */
inline nlohmann::json describe_envelope(const Settings& s) {
  double lo = std::min(s.u_idle, s.u_saturate), hi = std::max(s.u_idle, s.u_saturate);
  if (s.lever_b) {
    if (s.u_saturate > s.u_idle)
      hi = std::max(hi, s.u_max);
    else
      lo = std::min(lo, s.u_min);
  }
  return {{"constraint", s.constraint == Constraint::lower ? "lower" : "upper"},
          {"u_idle", s.u_idle},
          {"u_saturate", s.u_saturate},
          {"request_range", {lo, hi}}};
}

/** The law's state: the integral, the last proposal sent, the last
 *  applied MV. */
class Law {
 public:
  Law() = default;
  /** @p u_applied0: the MV applied at the start. Before the first poll
   *  u_prev is u_idle and nothing has been sent (see the file's comment). */
  Law(const Settings& s, double u_applied0) : s_(s), u_prev_(s.u_idle), u_applied_(u_applied0) {}

  /** Evaluate the band and advance the Lever-B integral; call once per poll. */
  Step poll(double y, double sp) {
    Step r;
    r.y = y;
    r.sp = sp;
    r.v = violation(s_.constraint, y, sp);
    r.v_band = r.v;
    // The band's place: shifting v moves the band, the request and the mode
    // with it. Skipped at the centred default so that its arithmetic is the
    // same as before the parameter existed.
    if (s_.band_offset != 0.5) r.v_band = r.v + (s_.band_offset - 0.5) * s_.pb;
    if (s_.hysteresis > 0.0) {
      // Lever C: a play of width h on v. The v the band reads stays where
      // it was until v has moved more than h away from it, then follows v
      // at that distance; a CV that wanders by less than h (noise about a
      // band edge) moves neither the request nor the mode. The mode is
      // classified on the same value, so the label never changes without
      // the request. The Lever-B integral keeps reading v itself.
      const double v_offset = r.v_band;
      if (have_band_) r.v_band = clip(v_band_, v_offset - s_.hysteresis, v_offset + s_.hysteresis);
      v_band_ = r.v_band;
      have_band_ = true;
    }
    r.mode = mode_of(r.v_band, s_.pb);
    r.alpha = alpha_of(r.v_band, s_.pb);
    r.u_A = s_.u_idle + r.alpha * (s_.u_saturate - s_.u_idle);
    if (s_.lever_b) {
      // One-sided: "at u_saturate" means at it or beyond, in the binding direction.
      const bool at_saturation = s_.u_saturate > s_.u_idle ? u_prev_ >= s_.u_saturate - 1e-9
                                                           : u_prev_ <= s_.u_saturate + 1e-9;
      // Anti-windup: while unsafe and already pushing as hard as allowed,
      // more integral cannot help. Otherwise integrate, but never below
      // zero, so the memory only ever adds effort in the binding direction
      // and bleeds off on the safe side until it locks at zero.
      if (!(r.v > 0.0 && at_saturation)) e_int_ = std::max(0.0, e_int_ + s_.dt * r.v);
      const double Ki = (s_.u_saturate - s_.u_idle) / (s_.pb * s_.Ti);
      u_extra_ = clip(Ki * e_int_, -span(), span()) + 0.0;  // + 0.0: no "-0" in logs and prompts
    }
    r.e_int = e_int_;
    r.u_extra = u_extra_;
    last_ = r;
    return r;
  }

  /** Shape a target request: add u_extra of the last poll, clip, slew
   *  against u_prev (the last proposal sent), clip again. Before anything
   *  was sent there is no previous request to slew from. */
  double finish(double u_target) const {
    double u = clip(u_target + u_extra_, s_.u_min, s_.u_max);
    if (!sent_) return u;
    const double step = max_step();
    u = clip(u, u_prev_ - step, u_prev_ + step);
    return clip(u, s_.u_min, s_.u_max);
  }

  /** Tell the law the proposal the agent sent this poll, after every stage
   *  (guard, slew, clip): the next poll's anti-windup looks at it. */
  void note_sent(double u_sent) {
    u_prev_ = u_sent;
    sent_ = true;
  }

  /** The rule proposal of the last poll. */
  double rule_proposal() const { return finish(last_.u_A); }

  /** The MV value applied after selection and clip; shown to an LLM
   *  agent, not used by the law. */
  void track(double u_applied) { u_applied_ = u_applied; }

  const Settings& settings() const { return s_; }
  const Step& last() const { return last_; }
  /** The proposal sent at the last poll (the slew's and the hold's u_prev). */
  double u_prev() const { return u_prev_; }
  double u_applied() const { return u_applied_; }
  double e_int() const { return e_int_; }
  double u_extra() const { return u_extra_; }
  /** Largest change of the request per poll [MV unit]. (span / 100 is
   *  exactly 1 for a 0..100 % MV, so the barn's steps are unchanged.) */
  double max_step() const { return s_.rate_max * s_.dt / 60.0 * (span() / 100.0); }
  /** The width of the MV's range. */
  double span() const { return s_.u_max - s_.u_min; }

 private:
  Settings s_;
  double u_prev_{0.0};     // the proposal sent at the last poll (u_idle before the first)
  bool sent_{false};       // a proposal was sent: the next request is slewed
  double u_applied_{0.0};  // the MV applied, as last tracked
  double e_int_{0.0};
  double u_extra_{0.0};
  double v_band_{0.0};      // the play's position (Lever C), once have_band_
  bool have_band_{false};
  Step last_;
};

/* ---- parameters shared by the rule and llm operators ------------------- */

/** Lever C's margin, `hysteresis` [CV units]: 0 (off, the default) up to
 *  the proportional band @p pb. Both operators read it under that key; the
 *  rule operator uses it as the width of a play on v (Law::poll), the llm
 *  operator as the margin of its mode transitions. */
inline double hysteresis_of(const sdk::Params& p, double pb) {
  const double h = p.number("hysteresis", 0.0);
  if (!(h >= 0.0 && h <= pb)) {
    std::ostringstream out;
    out << "must be within 0..pb (pb = " << pb << "), got " << h;
    throw sdk::ParamError(p.path("hysteresis"), out.str());
  }
  return h;
}

/** A setpoint: a constant, or the name of an observation signal. */
using Setpoint = sdk::SignalValue;

/** The identity parameters both operators read. */
struct Identity {
  std::string name;  ///< agent name (context)
  std::string cv;    ///< measured signal
  std::size_t cv_index{0};
  Setpoint sp;
  std::string unit;       ///< CV unit, for prompts only (default: the plant's)
  std::string mv_label;   ///< MV label, for prompts only
  std::string mv_unit;    ///< the MV's unit, from the plant
  std::string cv_format;  ///< {fmt} specs prompts print the CV and the MV with
  std::string mv_format;
  double initial_u{0.0};  ///< applied MV at the start (context "initial_u")
  Settings law;

  /** Read and check the identity params. @p lever_b_default differs between
   *  the rule operator (off) and the llm operator (on). */
  static Identity read(const sdk::Params& p, const sdk::Context& ctx, bool lever_b_default) {
    Identity id;
    id.name = ctx.name();
    id.cv = p.string("cv");
    id.cv_index = ctx.signal_index(id.cv, p.path("cv"));
    id.sp = Setpoint(p, "sp", "sp_" + id.name, ctx);

    const std::string c = p.string("constraint");
    if (c == "lower") {
      id.law.constraint = Constraint::lower;
    } else if (c == "upper") {
      id.law.constraint = Constraint::upper;
    } else {
      throw sdk::ParamError(p.path("constraint"),
                            "expected 'lower' or 'upper', got '" + c + "'");
    }
    const sdk::Context::MvInfo mv = ctx.mv_info(ctx.mv());
    id.law.u_min = mv.min;
    id.law.u_max = mv.max;
    id.mv_unit = mv.unit;
    id.mv_format = mv.format;
    const sdk::Context::SignalInfo cv = ctx.signal_info(id.cv);
    id.cv_format = cv.format;
    id.law.u_idle = within_range(p, "u_idle", mv);
    id.law.u_saturate = within_range(p, "u_saturate", mv);
    if (id.law.u_saturate == id.law.u_idle)
      throw sdk::ParamError(p.path("u_saturate"), "must differ from u_idle");
    if (!p.has("pb")) throw sdk::ParamError(p.path("pb"), "missing required parameter");
    id.law.pb = p.positive("pb", 1.0);
    id.law.rate_max = p.positive("rate_max", 10.0);
    id.law.lever_b = p.boolean("lever_b", lever_b_default);
    if (p.has("Ti")) id.law.Ti = seconds(p, "Ti");
    if (id.law.lever_b && !p.has("Ti"))
      throw sdk::ParamError(p.path("Ti"), "missing required parameter (Lever B is on)");
    id.unit = p.string("unit", cv.unit);
    id.mv_label = p.string("mv_label", ctx.mv());

    id.law.dt = ctx.period_s();
    if (!(id.law.dt > 0))
      throw std::invalid_argument("operator '" + id.name +
                                  "' needs a poll period (context period_s > 0)");
    id.initial_u = ctx.initial_u();
    return id;
  }

 private:
  static double within_range(const sdk::Params& p, const std::string& key, const sdk::Context::MvInfo& mv) {
    const double v = p.number(key);
    if (!(v >= mv.min && v <= mv.max))
      throw sdk::ParamError(p.path(key), "must be within the MV's range " + text(mv.min) + ".." + text(mv.max) +
                                             (mv.unit.empty() ? "" : " " + mv.unit) + ", got " + text(v));
    return v;
  }
  /** A number as a reader writes it (0, 0.05, 100), for messages. */
  static std::string text(double v) {
    std::ostringstream out;
    out << v;
    return out.str();
  }
  /** A plain number is seconds as is; a string is parsed as a duration. */
  static double seconds(const sdk::Params& p, const std::string& key) {
    const auto& v = p.raw().at(key);
    // Microseconds divided by 1e6 (correctly rounded), so 1800 and "30 min" agree.
    const double s = v.is_number() ? v.get<double>() : static_cast<double>(p.duration(key)) / 1e6;
    if (!(s > 0)) throw sdk::ParamError(p.path(key), "must be > 0 s, got " + v.dump());
    return s;
  }
};

}  // namespace arcmas::plugins::rule
