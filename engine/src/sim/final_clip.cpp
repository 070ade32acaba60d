#include "sim/final_clip.hpp"

#include <fmt/format.h>

namespace arcmas {

FinalClip final_clip_of(const nlohmann::json& stages, const std::string& mv, const InputInfo& in) {
  FinalClip out;
  bool undescribed = false;
  if (stages.is_array())
    for (const auto& st : stages) {
      if (!st.is_object() || !st.contains("stage") || !st.at("stage").is_number_integer()) continue;
      const std::string kind = st.value("selector", std::string{});
      if (kind == "clip") {
        const auto lo = st.find("lo"), hi = st.find("hi");
        if (lo != st.end() && hi != st.end() && lo->is_number() && hi->is_number()) {
          out.clip = std::make_pair(lo->get<double>(), hi->get<double>());
          out.stage = st.at("stage").get<int>();
        } else {
          undescribed = true;
        }
        continue;
      }
      // A rate limit moves the value from one within the clip; any other
      // stage selects a request, and a clip before it is not final.
      if (kind != "rate_limit") {
        out.clip.reset();
        out.stage = -1;
        undescribed = false;
      }
    }
  const std::string unit = in.signal.unit.empty() ? "" : " " + in.signal.unit;
  if (out.clip) {
    const bool outside = in.range_given && (out.clip->first < in.min || out.clip->second > in.max);
    out.verdict = outside ? FinalClip::Verdict::outside : FinalClip::Verdict::within;
    if (outside)
      out.message = fmt::format("the final clip of '{}' is [{}, {}], outside the plant's range {} to {}{}", mv,
                                out.clip->first, out.clip->second, in.min, in.max, unit);
  } else if (undescribed) {
    out.verdict = FinalClip::Verdict::undescribed;
  } else {
    out.verdict = FinalClip::Verdict::missing;
    out.message = fmt::format(
        "the network of MV '{}' ends with no clip; {}", mv,
        in.range_given ? fmt::format("the host clips its commands to the plant's range {} to {}{} and counts "
                                     "them (mv_outside_range_{})",
                                     in.min, in.max, unit, mv)
                       : std::string("the plant declares no range for it either, so its commands reach the "
                                     "plant as they are"));
  }
  return out;
}

}  // namespace arcmas
