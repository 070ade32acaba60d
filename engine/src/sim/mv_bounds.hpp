// What bounds each MV's command, as the assembly reads it from the plant and
// the orchestrator's network: the plant's declared range (the host clips
// every command to it, whatever the arbiter sent) and the network's final
// clip. And where the host finds the request of each element that may win an
// MV, so that a record can say when the winner's request equalled a bound
// (`tied_with`): a win that changed nothing the bound would not have done.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace arcmas {

struct MvBounds {
  /** The plant's range, when its describe() declares one; none: the host
   *  does not clip (0..100 is only what the agents and metrics assume). */
  std::optional<std::pair<double, double>> range;
  /** [lo, hi] of the network's final clip (a clip after its last selecting
   *  stage); none for a network without one, or a controller. */
  std::optional<std::pair<double, double>> clip;
};

/** Where the request of one element of one MV's network is read. */
struct RequestSource {
  enum class Kind { none, agent, signal, constant };
  Kind kind{Kind::none};
  std::size_t index{0};  // agent (proposal) or signal index
  double value{0.0};     // a constant init
};

/** RunState::tied: the bound a winner's request equalled, per MV. */
inline constexpr int32_t kTiedNone = -1;
inline constexpr int32_t kTiedClip = 0;
inline constexpr int32_t kTiedRange = 1;

/** "clip", "range", or null for kTiedNone. */
inline const char* tied_name(int32_t tied) {
  switch (tied) {
    case kTiedClip: return "clip";
    case kTiedRange: return "range";
    default: return nullptr;
  }
}

/** The bound (clip first, then range) that @p u equals exactly, or kTiedNone. */
inline int32_t tied_bound(const MvBounds& b, double u) {
  if (b.clip && (u == b.clip->first || u == b.clip->second)) return kTiedClip;
  if (b.range && (u == b.range->first || u == b.range->second)) return kTiedRange;
  return kTiedNone;
}

}  // namespace arcmas
