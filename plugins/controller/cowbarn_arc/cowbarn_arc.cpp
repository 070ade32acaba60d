#include "cowbarn_arc.hpp"

#include "arcmas/toolkit/json_text.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "cowbarn_arc_schema.hpp"

namespace arcmas::plugins {

namespace {

struct LoopDefaults {
  const char* cv;
  double Kc;  // [% per ppm] or [% per K]
  double Ti;  // [s]
};

// The paper's SIMC tuning.
constexpr std::array<LoopDefaults, CowbarnArc::kLoops> kDefaults{{
    {"T", -14.02, 334.0},  // tc_5
    {"C", -0.173, 387.0},  // cc_1000
    {"T", -14.02, 334.0},  // tc_20
    {"T", -14.02, 334.0},  // tc_0
    {"C", -0.173, 387.0},  // cc_3000
    {"T", 18.08, 334.0},   // tc_heater
}};

const char* kElements[] = {"u0", "tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater",
                           "clip"};

}  // namespace

CowbarnArc::CowbarnArc(const sdk::Params& given, const sdk::Context& context, sdk::Host&) {
  // u0, u_min and u_max take their defaults from the schema. The loops'
  // tunings differ per loop while their schema is shared, so they stay in
  // kDefaults.
  static const nlohmann::json schema = nlohmann::json::parse(cowbarn_arc_param_schema);
  const sdk::Params params = given.with_defaults(schema);
  const double dt = context.period_s();
  if (!(dt > 0)) throw std::invalid_argument("cowbarn_arc needs a period (context period_s > 0)");

  // Where u1 (fan) and u2 (heater) go in the output arrays.
  const std::vector<std::string> mvs = context.mvs();
  auto position = [&](const std::string& mv) {
    auto it = std::find(mvs.begin(), mvs.end(), mv);
    if (it == mvs.end()) throw std::invalid_argument("cowbarn_arc needs a plant input " + mv);
    return static_cast<std::size_t>(it - mvs.begin());
  };
  fan_mv_ = position("u1");
  heater_mv_ = position("u2");
  n_mv_ = mvs.size();

  // The integrators start at the initial applied MVs (back-calculation equilibrium).
  const double I_fan = context.initial_mv("u1"), I_heater = context.initial_mv("u2");

  for (int k = 0; k < kLoops; ++k) {
    const std::string name = kLoopNames[k];
    const auto p = params.child(name);
    cv_[k] = context.signal_index(p.string("cv", kDefaults[k].cv), p.path("cv"));
    sp_[k] = PiSetpoint(p, "sp", "sp_" + name, context);
    const double Kc = p.number("Kc", kDefaults[k].Kc);
    const double Ti = pi_time_constant_s(p, "Ti", kDefaults[k].Ti);
    const double Tt = pi_time_constant_s(p, "Tt", Ti);
    pi_[k] = PiBlock(Kc, Ti, Tt, dt, k == kTcHeater ? I_heater : I_fan);
  }
  u0_ = context.signal_index(params.string("u0"), params.path("u0"));
  u_min_ = params.number("u_min");
  u_max_ = params.number("u_max");
  if (!(u_min_ <= u_max_)) throw sdk::ParamError(params.path("u_max"), "must not be below u_min");
}

nlohmann::json CowbarnArc::describe() const {
  return {{"elements", std::vector<std::string>(std::begin(kElements), std::end(kElements))},
          {"conditioning", {"clip"}}};
}

void CowbarnArc::step(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) {
  if (out.n_mv != n_mv_)
    throw std::runtime_error("cowbarn_arc: expected " + std::to_string(n_mv_) + " MVs, got " +
                             std::to_string(out.n_mv));
  const double* s = in.signals;
  std::array<double, kLoops> r{};
  for (int k = 0; k < kLoops; ++k) r[k] = pi_[k].propose(sp_[k].value(s), s[cv_[k]]);

  // Element index of loop k is k + 1.
  double u = s[u0_];
  int w = kU0;
  if (r[kTc5] < u) u = r[kTc5], w = kTc5 + 1;
  if (r[kCc1000] > u) u = r[kCc1000], w = kCc1000 + 1;
  if (r[kTc20] > u) u = r[kTc20], w = kTc20 + 1;
  if (r[kTc0] < u) u = r[kTc0], w = kTc0 + 1;
  if (r[kCc3000] > u) u = r[kCc3000], w = kCc3000 + 1;
  // The clip is a conditioning stage: the winner stays the loop whose
  // request reached the MV, and the clip is reported beside it.
  int clipped = -1;
  if (u < u_min_) {
    u = u_min_, clipped = kClip;
  } else if (u > u_max_) {
    u = u_max_, clipped = kClip;
  }
  const double u1 = u;
  winner_fan_ = w;
  clipped_fan_ = clipped;

  u = r[kTcHeater];
  w = kTcHeater + 1;
  clipped = -1;
  if (u < u_min_) {
    u = u_min_, clipped = kClip;
  } else if (u > u_max_) {
    u = u_max_, clipped = kClip;
  }
  const double u2 = u;
  winner_heater_ = w;
  clipped_heater_ = clipped;

  out.mv[fan_mv_] = u1;
  out.winner[fan_mv_] = winner_fan_;
  out.mv[heater_mv_] = u2;
  out.winner[heater_mv_] = winner_heater_;
  if (out.conditioned) {
    out.conditioned[fan_mv_] = clipped_fan_;
    out.conditioned[heater_mv_] = clipped_heater_;
  }

  // Back-calculation with the applied values.
  for (int k = 0; k < kLoops; ++k) pi_[k].applied(k == kTcHeater ? u2 : u1);
}

nlohmann::json CowbarnArc::record() const { return nlohmann::json::parse(record_text()); }

std::string CowbarnArc::record_text() const {
  std::string out;
  write_record(out);
  return out;
}

// Written directly into the host's buffer: the host asks for it at every
// change of a winner.
void CowbarnArc::write_record(std::string& out) const {
  out += "{\"u_raw\":{";
  for (int k = 0; k < kLoops; ++k) {
    out += k ? ",\"" : "\"";
    out += kLoopNames[k];
    out += "\":";
    sdk::append_json_number(out, pi_[k].u_raw());
  }
  out += "},\"winner\":{\"u1\":\"";
  out += kElements[winner_fan_];
  out += "\",\"u2\":\"";
  out += kElements[winner_heater_];
  out += "\"}}";
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::CowbarnArc, "cowbarn_arc", "0.1.0", cowbarn_arc_param_schema)
