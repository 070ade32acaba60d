// The final clip of one MV's selector network, read from the network the
// orchestrator describes: whether the chain ends in a clip, and whether that
// clip lies within the plant's declared range. The assembly acts on the
// verdict (a warning for a missing clip, a refusal for one outside the
// range) and `design check` reports the same verdict as a finding.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "sim/signal_info.hpp"

namespace arcmas {

struct FinalClip {
  enum class Verdict {
    within,       // a final clip inside the plant's range (or the plant declares none)
    outside,      // a final clip wider than the plant's range
    missing,      // no clip after the last stage that selects a request
    undescribed,  // a final clip whose bounds the orchestrator does not describe
  };
  Verdict verdict{Verdict::missing};
  /** [lo, hi] of the final clip, for within and outside. */
  std::optional<std::pair<double, double>> clip;
  /** The clip's stage index, or -1. */
  int stage{-1};
  /** What a message about it says, for outside and missing; without the
   *  orchestrator's name. */
  std::string message;
};

/** The final clip of MV @p mv, whose network is @p stages (the orchestrator's
 *  describe() "network" entry: stages with "stage", "selector" and, for a
 *  clip, "lo" and "hi"). A clip counts as final when no stage that selects
 *  a request comes after it (a rate limit after it may). */
FinalClip final_clip_of(const nlohmann::json& stages, const std::string& mv, const InputInfo& input);

}  // namespace arcmas
