/**
 * @file poll_context.hpp
 * @brief What a constraint-defending agent knows at one poll, as named
 *        values: the llm operator renders its prompt templates with them
 *        (and sends them as the request's "context"), the python operator
 *        hands them to the agent's propose().
 *
 * One class, so that both plugins see the very same values: the agent's
 * identity, this poll's rule quantities (from rule_law.hpp), the trend of
 * the CV, how long the constraint has been binding, the previous request,
 * the applied MV, the Lever-B memory, the recent history (Lever D) and
 * Lever C's settings with the mode in force. Lever C's values are left out
 * of the context (context_json(), append_context()) when it is off, so an
 * agent without it gets the context it always got.
 *
 * This header uses {fmt}: a plugin that includes it links fmt::fmt.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "arcmas/time.hpp"
#include "arcmas/toolkit/prompt_template.hpp"
#include "arcmas/toolkit/value_format.hpp"
#include "rule_law.hpp"

namespace arcmas::plugins::rule {

/** Lever C's settings as an agent declares them; off by default. */
struct LeverCSettings {
  double hysteresis{0.0};         ///< margin of the mode transitions [CV units], 0 = off
  bool continuous_target{false};  ///< the answer may give u_target
  bool on() const { return hysteresis > 0.0 || continuous_target; }
};

class PollContext {
 public:
  // The values, in slot order (fields() below gives their names and kinds
  // in the same order). The words around them are the scenario's; only
  // generic ones (mode names, the zone, the direction of the constraint)
  // are made here.
  enum Slot : std::size_t {
    // the agent's identity (sp is read at every poll, it may be a signal)
    kName,
    kCv,
    kUnit,
    kMvLabel,
    kMvUnit,
    kSp,
    kConstraint,
    kRelation,
    kPushUp,
    kPush,
    kSatisfiedBy,
    kPb,
    kUIdle,
    kUSaturate,
    kSafetyOverride,
    // this poll
    kT,
    kY,
    kV,
    kTrend,
    kAbsV,
    kHalfPb,
    kZone,
    kAlpha,
    kAlphaPct,
    kRecommendedMode,
    kPrevRequest,
    kAppliedMv,
    // the memory (Lever B)
    kBindingS,
    kEInt,
    kUExtra,
    kLeverB,
    kTi,
    // the recent history (Lever D)
    kHistorySize,
    kRecommendedModes,
    kAnsweredModes,
    kMeasurements,
    kPeakToPeak,
    kFlips,
    kOscillating,
    // Lever C (in the context only when it is on)
    kHysteresis,
    kModeInForce,
    kContinuousTarget,
    kSlotCount
  };

  /** The names and kinds of the values (the placeholders a prompt template may use). */
  static const sdk::PromptFields& fields() {
    using Kind = sdk::PromptFields::Kind;
    static const sdk::PromptFields f = {
        {"name", Kind::text},          // the agent's name
        {"cv", Kind::text},            // the measured signal
        {"unit", Kind::text},          // its unit ("" when none is given)
        {"mv_label", Kind::text},      // the MV's label
        {"mv_unit", Kind::text},       // the MV's unit, from the plant ("" when none)
        {"sp", Kind::number},          // the setpoint at this poll
        {"constraint", Kind::text},    // "lower" or "upper"
        {"relation", Kind::text},      // ">=" (lower) or "<=" (upper): the safe side
        {"push_up", Kind::flag},       // u_saturate > u_idle
        {"push", Kind::text},          // "UP" or "DOWN"
        {"satisfied_by", Kind::text},  // "large" or "small": the MV that satisfies the constraint
        {"pb", Kind::number},          // the proportional band
        {"u_idle", Kind::number},
        {"u_saturate", Kind::number},
        {"safety_override", Kind::flag},
        {"t", Kind::integer},               // simulated time [whole s]
        {"y", Kind::number},                // the measurement
        {"v", Kind::number},                // signed distance from sp, positive on the unsafe side
        {"trend", Kind::number},            // change of y per minute since the last poll
        {"abs_v", Kind::number},            // |v|
        {"half_pb", Kind::number},          // pb / 2
        {"zone", Kind::text},               // "below band", "inside band" or "above band"
        {"alpha", Kind::number},            // the rule's linear intensity, 0..1
        {"alpha_pct", Kind::integer},       // the same as the whole percent an answer gives
        {"recommended_mode", Kind::text},   // IDLE, ACTIVE or SATURATED
        {"prev_request", Kind::number},     // the request proposed at the previous poll [MV unit]
        {"applied_mv", Kind::number},       // the MV applied since [MV unit]
        {"binding_s", Kind::number},        // how long v has been > 0 without a break [s]
        {"e_int", Kind::number},            // the integrated violation
        {"u_extra", Kind::number},          // the memory term added to every request [MV unit]
        {"lever_b", Kind::flag},            // whether the memory is on
        {"Ti", Kind::number},               // its integral time [s]; 0 when it is off
        {"history_size", Kind::integer},    // polls in the history window
        {"recommended_modes", Kind::text},  // one letter per poll, oldest first (I, A, S)
        {"answered_modes", Kind::text},     // the same for the answers ('-' none, '?' this poll)
        {"measurements", Kind::text},       // y at each poll in the CV's format, space-separated
        {"peak_to_peak", Kind::number},     // max - min of those
        {"flips", Kind::integer},           // changes of the recommended mode in the window
        {"oscillating", Kind::flag},        // flips >= oscillation_flips
        {"hysteresis", Kind::number},       // Lever C: margin of the mode transitions; 0 when off
        {"mode_in_force", Kind::text},      // the mode proposed at the last poll ("none" before the first)
        {"continuous_target", Kind::flag},  // Lever C: the answer may give u_target
    };
    if (f.size() != kSlotCount) throw std::logic_error("the poll context's fields and their slots disagree");
    return f;
  }

  using LeverC = LeverCSettings;

  PollContext() = default;
  /** @p history_n polls in the window (>= 1), @p oscillation_flips flips
   *  that raise the oscillation flag. A value without a spec prints as the
   *  plant formats its signal: the CV's format for CV-valued slots, the
   *  MV's for MV-valued ones. */
  PollContext(const Identity& id, std::size_t history_n, int oscillation_flips, bool safety_override,
              double prev_request, LeverC lever_c = {})
      : id_(id),
        cv_format_("{:" + id.cv_format + "}"),
        history_n_(history_n),
        oscillation_flips_(oscillation_flips),
        safety_override_(safety_override),
        lever_c_(lever_c),
        prev_request_(prev_request) {
    for (std::size_t slot : {kSp, kPb, kY, kV, kTrend, kAbsV, kHalfPb, kPeakToPeak, kHysteresis})
      values_.format(slot, id.cv_format);
    for (std::size_t slot : {kUIdle, kUSaturate, kPrevRequest, kAppliedMv, kUExtra}) values_.format(slot, id.mv_format);
  }

  /** Advance to this poll (after law.poll() gave @p s) and set every value.
   *  The history's answer for this poll is unknown until answered(). */
  void poll(SimTime t_us, const Step& s, const Law& law) {
    const double dt = id_.law.dt;
    trend_ = have_prev_y_ ? (s.y - prev_y_) / dt * 60.0 : 0.0;
    if (s.v > 0.0) {
      if (!unsafe_since_) unsafe_since_ = t_us;
    } else {
      unsafe_since_.reset();
    }
    binding_s_ = unsafe_since_ ? to_seconds(t_us - *unsafe_since_) : 0.0;

    // Lever D. The flips are counted on the modes the rule recommended,
    // not on the modes an agent answered. This is our reading of the
    // source: counted on the answers, an agent that overrides the rule
    // could keep its own oscillation flag raised (or lowered) by the
    // answers it gives.
    history_.push_back(HistoryEntry{s.mode, -1, s.y});
    while (history_.size() > history_n_) history_.pop_front();
    flips_ = 0;
    for (std::size_t i = 1; i < history_.size(); ++i)
      if (history_[i].recommended != history_[i - 1].recommended) ++flips_;
    oscillating_ = flips_ >= oscillation_flips_;
    fill(t_us, s, law);
  }

  /** The mode the agent's answer gave at this poll (shown in later polls' history). */
  void answered(int mode) { history_.back().answered = mode; }
  /** The request sent at this poll, after every stage, its measurement
   *  and the mode proposed with it: the next poll's previous request,
   *  trend and mode in force. */
  void sent(double u, double y, int mode) {
    prev_request_ = u;
    prev_y_ = y;
    have_prev_y_ = true;
    mode_in_force_ = mode;
  }

  /** Every value, Lever C's included (the templates may name them). */
  const sdk::PromptValues& values() const { return values_; }
  /** The values as the agent's context: an object by name, without
   *  Lever C's when it is off. */
  nlohmann::json context_json() const {
    nlohmann::json out = values_.to_json();
    if (!lever_c_.on())
      for (std::size_t slot : lever_c_slots()) out.erase(fields()[slot].name);
    return out;
  }
  /** context_json().dump() appended to @p out, written directly. */
  void append_context(std::string& out) const {
    static const std::vector<std::size_t> kNone;
    values_.append_json(out, lever_c_.on() ? kNone : lever_c_slots());
  }
  const LeverC& lever_c() const { return lever_c_; }
  /** The mode proposed at the last poll; -1 before the first. */
  int mode_in_force() const { return mode_in_force_; }
  int flips() const { return flips_; }
  bool oscillating() const { return oscillating_; }

 private:
  struct HistoryEntry {
    int recommended{kIdle};
    int answered{-1};  // -1: no valid answer (yet)
    double y{0.0};
  };

  void fill(SimTime t_us, const Step& s, const Law& agent_law) {
    const auto& law = id_.law;
    auto& p = values_;
    if (!constants_set_) {
      // The agent's identity and settings: the same at every poll.
      const bool up = law.u_saturate > law.u_idle;
      const bool lower = law.constraint == Constraint::lower;
      p.text(kName, id_.name);
      p.text(kCv, id_.cv);
      p.text(kUnit, id_.unit);
      p.text(kMvLabel, id_.mv_label);
      p.text(kMvUnit, id_.mv_unit);
      p.text(kConstraint, lower ? "lower" : "upper");
      p.text(kRelation, lower ? ">=" : "<=");
      p.flag(kPushUp, up);
      p.text(kPush, up ? "UP" : "DOWN");
      p.text(kSatisfiedBy, up ? "large" : "small");
      p.number(kPb, law.pb);
      p.number(kUIdle, law.u_idle);
      p.number(kUSaturate, law.u_saturate);
      p.flag(kSafetyOverride, safety_override_);
      p.flag(kLeverB, law.lever_b);
      p.number(kTi, law.lever_b ? law.Ti : 0.0);
      p.number(kHysteresis, lever_c_.hysteresis);
      p.flag(kContinuousTarget, lever_c_.continuous_target);
      constants_set_ = true;
    }
    p.number(kSp, s.sp);

    p.integer(kT, static_cast<std::int64_t>(t_us / kMicrosPerSecond));
    p.number(kY, s.y);
    p.number(kV, s.v);
    p.number(kTrend, trend_);
    p.number(kAbsV, std::abs(s.v));
    p.number(kHalfPb, law.pb / 2.0);
    p.text(kZone, s.mode == kIdle        ? "below band"
                  : s.mode == kSaturated ? "above band"
                                         : "inside band");
    p.number(kAlpha, s.alpha);
    p.integer(kAlphaPct, sdk::band::intensity_percent(s.alpha));
    p.text(kRecommendedMode, mode_name(s.mode));
    p.number(kPrevRequest, prev_request_);
    p.number(kAppliedMv, agent_law.u_applied());

    p.number(kBindingS, binding_s_);
    p.number(kEInt, s.e_int);
    p.number(kUExtra, s.u_extra);

    std::string rec, ans, values;
    double lo = history_.front().y, hi = lo;
    for (std::size_t i = 0; i < history_.size(); ++i) {
      const auto& h = history_[i];
      rec += mode_letter(h.recommended);
      ans += i + 1 == history_.size() ? '?' : mode_letter(h.answered);
      if (!values.empty()) values += ' ';
      cv_format_.append(values, h.y);
      lo = std::min(lo, h.y);
      hi = std::max(hi, h.y);
    }
    p.integer(kHistorySize, static_cast<std::int64_t>(history_.size()));
    p.text(kRecommendedModes, std::move(rec));
    p.text(kAnsweredModes, std::move(ans));
    p.text(kMeasurements, std::move(values));
    p.number(kPeakToPeak, hi - lo);
    p.integer(kFlips, flips_);
    p.flag(kOscillating, oscillating_);

    p.text(kModeInForce, mode_in_force_ < 0 ? "none" : mode_name(mode_in_force_));
  }

  static const std::vector<std::size_t>& lever_c_slots() {
    static const std::vector<std::size_t> slots = {kHysteresis, kModeInForce, kContinuousTarget};
    return slots;
  }

  Identity id_;  // a copy: the owner may move
  sdk::ValueFormat cv_format_;   // "{:SPEC}" of the CV's format
  std::size_t history_n_{12};
  int oscillation_flips_{5};
  bool safety_override_{false};
  LeverC lever_c_;
  sdk::PromptValues values_{fields()};
  bool constants_set_{false};  // values_ holds the identity's and the settings' values

  std::deque<HistoryEntry> history_;
  bool have_prev_y_{false};
  double prev_y_{0.0};
  double prev_request_{0.0};
  int mode_in_force_{-1};                // the mode proposed at the last poll; -1 before the first
  std::optional<SimTime> unsafe_since_;  // start of the current run of v > 0
  double trend_{0.0};
  double binding_s_{0.0};
  int flips_{0};
  bool oscillating_{false};
};

}  // namespace arcmas::plugins::rule
