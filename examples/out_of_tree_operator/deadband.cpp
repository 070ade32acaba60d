// "deadband": on/off control with hysteresis, as a thermostat does it.
//
// With the signal below sp - band/2 the operator asks for u_high; above
// sp + band/2 it asks for u_low; inside the band it holds its last answer, so
// the output does not chatter around the set point. With "reverse": true the
// sides swap (u_high when the signal is too high, as for a cooler).
//
// Built out of tree against the installed SDK: see README.md.
#include <arcmas/sdk/plugin.hpp>

#include "deadband_schema.hpp"  // generated from deadband.schema.json

namespace example {

namespace sdk = arcmas::sdk;

class Deadband final : public sdk::Operator {
 public:
  Deadband(const sdk::Params& params, const sdk::Context& context, sdk::Host& host)
      : cv_index_(context.signal_index(params.string("cv"), params.path("cv"))),
        sp_(params.number("sp")),
        u_low_(params.number("u_low")),
        u_high_(params.number("u_high")),
        half_band_(params.positive("band", 1.0) / 2.0),
        reverse_(params.boolean("reverse", false)) {
    host.info("deadband '" + context.name() + "' on " + params.string("cv"));
  }

  nlohmann::json describe() const override { return {{"log", "on_change"}}; }

  sdk::Proposal propose(const sdk::Observation& obs) override {
    last_cv_ = obs[cv_index_];
    const bool below = last_cv_ < sp_ - half_band_;
    const bool above = last_cv_ > sp_ + half_band_;
    if (below || above) on_ = (below != reverse_);
    // Inside the band: keep on_ as it was (off before the first switch).
    sdk::Proposal p;
    p.u = on_ ? u_high_ : u_low_;
    p.mode = on_ ? 1 : 0;
    p.mode_name = on_ ? "HIGH" : "LOW";
    return p;
  }

  nlohmann::json record() const override {
    return {{"cv", last_cv_}, {"e", sp_ - last_cv_}, {"on", on_}};
  }

 private:
  std::size_t cv_index_;
  double sp_, u_low_, u_high_, half_band_;
  bool reverse_;
  bool on_{false};
  double last_cv_{0.0};
};

}  // namespace example

ARCMAS_PLUGIN(example::Deadband, "deadband", "1.0.0", deadband_param_schema)
