#include "quadtank_pi.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "quadtank_pi_schema.hpp"

namespace arcmas::plugins {

QuadtankPi::QuadtankPi(const sdk::Params& params, const sdk::Context& context, sdk::Host&) {
  const double dt = context.period_s();
  if (!(dt > 0)) throw std::invalid_argument("quadtank_pi needs a period (context period_s > 0)");
  const std::vector<std::string> mvs = context.mvs();
  n_mv_ = mvs.size();
  std::vector<std::string> names;
  for (std::size_t k = 0; k < pumps_.size(); ++k) {
    Pump& pump = pumps_[k];
    const std::string mv = kPumps[k];
    const auto it = std::find(mvs.begin(), mvs.end(), mv);
    if (it == mvs.end()) throw std::invalid_argument("quadtank_pi needs a plant input " + mv);
    pump.mv = static_cast<std::size_t>(it - mvs.begin());
    const auto range = context.mv_info(mv);
    pump.lo = range.min;
    pump.hi = range.max;
    // The integrators start at the initial pump voltage (bumpless).
    const double I0 = context.initial_mv(mv);
    const auto p = params.child(mv);
    for (int b = 0; b < kBlocks; ++b) {
      const auto q = p.child(b == kLoop ? "loop" : "guard");
      pump.name[b] = q.string("name");
      if (std::find(names.begin(), names.end(), pump.name[b]) != names.end())
        throw sdk::ParamError(q.path("name"), "'" + pump.name[b] + "' names another block already");
      if (pump.name[b] == "clip") throw sdk::ParamError(q.path("name"), "'clip' names the clip stage");
      names.push_back(pump.name[b]);
      pump.cv[b] = context.signal_index(q.string("cv"), q.path("cv"));
      pump.sp[b] = PiSetpoint(q, "sp", "sp_" + pump.name[b], context);
      const double Ti = pi_time_constant_s(q, "Ti");
      pump.pi[b] = PiBlock(q.number("Kc"), Ti, pi_time_constant_s(q, "Tt", Ti), dt, I0);
    }
  }
}

nlohmann::json QuadtankPi::describe() const {
  std::vector<std::string> elements;
  for (const auto& pump : pumps_)
    for (const auto& n : pump.name) elements.push_back(n);
  elements.push_back("clip");
  return {{"elements", elements}, {"conditioning", {"clip"}}};
}

void QuadtankPi::step(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) {
  if (out.n_mv != n_mv_)
    throw std::runtime_error("quadtank_pi: expected " + std::to_string(n_mv_) + " MVs, got " +
                             std::to_string(out.n_mv));
  const double* s = in.signals;
  for (std::size_t k = 0; k < pumps_.size(); ++k) {
    Pump& pump = pumps_[k];
    const int first = static_cast<int>(k) * kBlocks;  // element index of the loop
    const double loop = pump.pi[kLoop].propose(pump.sp[kLoop].value(s), s[pump.cv[kLoop]]);
    const double guard = pump.pi[kGuard].propose(pump.sp[kGuard].value(s), s[pump.cv[kGuard]]);
    double u = loop;
    pump.winner = first + kLoop;
    if (guard < u) u = guard, pump.winner = first + kGuard;
    pump.clipped = -1;
    if (u < pump.lo) {
      u = pump.lo, pump.clipped = clip_element_;
    } else if (u > pump.hi) {
      u = pump.hi, pump.clipped = clip_element_;
    }
    out.mv[pump.mv] = u;
    out.winner[pump.mv] = pump.winner;
    if (out.conditioned) out.conditioned[pump.mv] = pump.clipped;
    // Back-calculation with the applied value.
    for (auto& pi : pump.pi) pi.applied(u);
  }
}

nlohmann::json QuadtankPi::record() const {
  nlohmann::json u_raw = nlohmann::json::object(), winner = nlohmann::json::object();
  const auto names = describe().at("elements");
  for (std::size_t k = 0; k < pumps_.size(); ++k) {
    for (int b = 0; b < kBlocks; ++b) u_raw[pumps_[k].name[b]] = pumps_[k].pi[b].u_raw();
    winner[kPumps[k]] = names[static_cast<std::size_t>(pumps_[k].winner)];
  }
  return {{"u_raw", u_raw}, {"winner", winner}};
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::QuadtankPi, "quadtank_pi", "0.1.0", quadtank_pi_param_schema)
