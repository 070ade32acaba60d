#include "sim/command_conditioning.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

CommandConditioning::CommandConditioning(Document& doc, const std::vector<MvConditioning>& spec,
                                         const std::vector<std::string>& mvs, const std::vector<double>& initial,
                                         double period_s, int32_t clip_element, int32_t rate_element)
    : per_mv_(mvs.size()), last_(initial), clip_element_(clip_element), rate_element_(rate_element) {
  for (const auto& s : spec) {
    const auto it = std::find(mvs.begin(), mvs.end(), s.mv);
    if (it == mvs.end()) {
      std::string known;
      for (const auto& m : mvs) known += (known.empty() ? "" : ", ") + m;
      throw ConfigError(locate(doc.map, s.pointer, fmt::format("unknown MV '{}'; the plant has {}", s.mv, known)));
    }
    PerMv& p = per_mv_[static_cast<std::size_t>(it - mvs.begin())];
    p.clip = s.clip;
    if (s.rate_limit) p.limit = sdk::MoveLimit(*s.rate_limit, period_s);
    uses_clip_ = uses_clip_ || s.clip.has_value();
    uses_rate_limit_ = uses_rate_limit_ || s.rate_limit.has_value();
  }
}

void CommandConditioning::apply(double* mv, int32_t* conditioned) {
  for (std::size_t m = 0; m < per_mv_.size(); ++m) {
    const PerMv& p = per_mv_[m];
    double& v = mv[m];
    if (p.clip) {
      const double clipped = std::clamp(v, p.clip->first, p.clip->second);
      if (clipped != v) {
        v = clipped;
        conditioned[m] = clip_element_;
      }
    }
    if (p.limit && p.limit->apply(last_[m], v)) conditioned[m] = rate_element_;
    last_[m] = v;
  }
}

}  // namespace arcmas
