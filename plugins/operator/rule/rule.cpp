#include "rule.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "arcmas/toolkit/dumped_json.hpp"
#include "rule_schema.hpp"

namespace arcmas::plugins {

namespace {

// Where the band sits, `band_offset`: the fraction of it on the safe side
// of the setpoint, 0..1 (0.5, the default, centres it). The llm operator
// does not read it: its recommended mode is the paper's centred band.
double band_offset_of(const sdk::Params& p) {
  const double f = p.number("band_offset", 0.5);
  if (!(f >= 0.0 && f <= 1.0)) {
    std::ostringstream out;
    out << "must be within 0..1 (the fraction of the band on the safe side), got " << f;
    throw sdk::ParamError(p.path("band_offset"), out.str());
  }
  return f;
}

rule::Identity read_identity(const sdk::Params& params, const sdk::Context& context) {
  rule::Identity id = rule::Identity::read(params, context, /*lever_b_default=*/false);
  id.law.hysteresis = rule::hysteresis_of(params, id.law.pb);
  id.law.band_offset = band_offset_of(params);
  return id;
}

}  // namespace

RuleOperator::RuleOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host&)
    : id_(read_identity(params, context)),
      law_(id_.law, id_.initial_u) {}

nlohmann::json RuleOperator::describe() const {
  // No state is shared between instances, so agents may be polled in parallel;
  // a poll computes in microseconds and never waits, so the host need not
  // give it a thread. "cv": the signal it controls, for a supervisor's view.
  nlohmann::json d = {{"log", "every_poll"}, {"concurrent", true}, {"may_block", false}, {"cv", id_.cv}};
  // Its side, envelope and request range, for `design check`.
  d.update(rule::describe_envelope(id_.law));
  return d;
}

sdk::Proposal RuleOperator::propose(const sdk::Observation& obs) {
  const double y = obs[id_.cv_index];
  const double sp = id_.sp.value(obs.signals);
  if (!std::isfinite(y) || !std::isfinite(sp))
    throw std::runtime_error("rule '" + id_.name + "': measurement or setpoint is not finite");
  const rule::Step s = law_.poll(y, sp);
  u_rule_ = law_.finish(s.u_A);
  law_.note_sent(u_rule_);
  return sdk::Proposal{u_rule_, s.mode, rule::mode_name(s.mode)};
}

void RuleOperator::applied(SimTime, double u_applied) { law_.track(u_applied); }

nlohmann::json RuleOperator::record() const {
  const rule::Step& s = law_.last();
  nlohmann::json r = {{"y", s.y}, {"sp", s.sp}, {"v", s.v}, {"mode", rule::mode_name(s.mode)}, {"alpha", s.alpha}, {"u_rule", u_rule_}, {"e_int", s.e_int}, {"u_extra", s.u_extra}};
  // With Lever C on or the band moved, the v the centred band read
  // (otherwise that is v itself).
  if (id_.law.shifts_v()) r["v_band"] = s.v_band;
  return r;
}

// The keys in the order dump() sorts them, so the text is record().dump()
// (the plugin's tests compare the two): a Rule-MAS run logs every poll of
// six agents, and building each record as a document cost more than the poll.
void RuleOperator::write_record(std::string& out) const {
  const rule::Step& s = law_.last();
  const auto field = [&out](const char* key_and_colon, double v) {
    out += key_and_colon;
    sdk::append_dumped_number(out, v);
  };
  field("{\"alpha\":", s.alpha);
  field(",\"e_int\":", s.e_int);
  out += ",\"mode\":";
  if (const char* mode = rule::mode_name(s.mode)) {
    out += '"';
    out += mode;
    out += '"';
  } else {
    out += "null";
  }
  field(",\"sp\":", s.sp);
  field(",\"u_extra\":", s.u_extra);
  field(",\"u_rule\":", u_rule_);
  field(",\"v\":", s.v);
  if (id_.law.shifts_v()) field(",\"v_band\":", s.v_band);
  field(",\"y\":", s.y);
  out += '}';
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::RuleOperator, "rule", "0.1.0", rule_param_schema)
