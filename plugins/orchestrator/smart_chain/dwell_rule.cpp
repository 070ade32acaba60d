#include "dwell_rule.hpp"

namespace arcmas::plugins {

DwellRule::DwellRule(const SelectorNetwork& network, std::optional<double> margin, double band)
    : margin_(margin), band_(band) {
  for (std::size_t m = 0; m < network.n_mv(); ++m) state_.emplace_back(network.stages(m).size());
}

SelectorNetwork::Selection DwellRule::select(std::size_t mv, std::size_t stage,
                                             const SelectorNetwork::Stage& s,
                                             SelectorNetwork::Selection in, const double* proposals) {
  using Kind = SelectorNetwork::Kind;
  const SelectorNetwork::Selection raw = SelectorNetwork::plain(s, in, proposals);
  const bool raw_binds = raw.u != in.u;  // a member strictly beyond the input won
  State& st = state_[mv][stage];
  if (st.holder >= 0 && raw.element != st.holder && t_us_ - st.won_at < dwell_us_) {
    const double held = proposals[st.source];
    const double dir = s.kind == Kind::Min ? -1.0 : 1.0;  // the stage's binding direction
    // Beyond the input; or, when no member binds, at most the hold band
    // short of it.
    const bool binds = (held - in.u) * dir > 0.0;
    const bool within_band = !raw_binds && band_ > 0.0 && (in.u - held) * dir < band_;
    const bool takeover = raw_binds && margin_ && (raw.u - held) * dir > *margin_;
    if ((binds || within_band) && !takeover) {
      holds_.push_back({mv, stage, st.holder, raw.element, held, raw.u});
      return {held, st.holder};
    }
  }
  if (raw_binds) {
    for (const auto& c : s.candidates)
      if (c.element == raw.element) st.source = c.source;
    st.holder = raw.element;
    st.won_at = t_us_;
  }
  return raw;
}

}  // namespace arcmas::plugins
