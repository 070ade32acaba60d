#include "pi.hpp"

#include <cmath>
#include <stdexcept>

#include "arcmas/toolkit/dumped_json.hpp"
#include "pi_schema.hpp"

namespace arcmas::plugins {

PiOperator::PiOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host&) {
  cv_ = params.string("cv");
  cv_index_ = context.signal_index(cv_, params.path("cv"));
  sp_ = PiSetpoint(params, "sp", "sp_" + context.name(), context);
  const double Kc = params.number("Kc");
  if (!params.has("Ti")) throw sdk::ParamError(params.path("Ti"), "missing required parameter");
  const double Ti = pi_time_constant_s(params, "Ti");
  const double Tt = pi_time_constant_s(params, "Tt", Ti);
  const double dt = context.period_s();
  if (!(dt > 0)) throw std::invalid_argument("pi needs a poll period (context period_s > 0)");
  has_u_init_ = params.has("u_init");
  pi_ = PiBlock(Kc, Ti, Tt, dt, params.number("u_init", 0.0));
  if (params.has("pb")) pb_ = params.positive("pb", 1.0);
}

sdk::Proposal PiOperator::propose(const sdk::Observation& obs) {
  last_sp_ = sp_.value(obs.signals);
  last_y_ = obs[cv_index_];
  sdk::Proposal p;
  p.u = pi_.propose(last_sp_, last_y_);
  proposed_ = true;
  started_ = true;
  if (pb_) {
    // Where the measurement sits relative to the band sp +- pb.
    const double e = pi_.error();
    if (e > *pb_) {
      p.mode = 0, p.mode_name = "BELOW";
    } else if (e < -*pb_) {
      p.mode = 2, p.mode_name = "ABOVE";
    } else {
      p.mode = 1, p.mode_name = "IN_BAND";
    }
  }
  return p;
}

void PiOperator::applied(SimTime, double u_applied) {
  if (!started_) {
    // Before the first poll the engine tells us the initial MV: starting
    // the integrator there is the back-calculation equilibrium.
    if (!has_u_init_) pi_.set_integrator(u_applied);
    return;
  }
  // One integrator step per proposal; a repeated report of the same
  // selection must not integrate twice.
  if (!proposed_) return;
  pi_.applied(u_applied);
  proposed_ = false;
}

nlohmann::json PiOperator::record() const {
  return {{"e", pi_.error()}, {"u_raw", pi_.u_raw()}, {"I", pi_.integrator()}, {"sp", last_sp_}, {"y", last_y_}};
}

// The keys in dump()'s sorted order ("I" sorts before the lower-case keys),
// so the text is record().dump(); the tests compare the two. A PI team logs
// up to six agents at the sample rate, and a built document cost about as
// much as the rest of a sample.
void PiOperator::write_record(std::string& out) const {
  out += "{\"I\":";
  sdk::append_dumped_number(out, pi_.integrator());
  out += ",\"e\":";
  sdk::append_dumped_number(out, pi_.error());
  out += ",\"sp\":";
  sdk::append_dumped_number(out, last_sp_);
  out += ",\"u_raw\":";
  sdk::append_dumped_number(out, pi_.u_raw());
  out += ",\"y\":";
  sdk::append_dumped_number(out, last_y_);
  out += '}';
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::PiOperator, "pi", "0.1.0", pi_param_schema)
