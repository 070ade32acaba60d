// The tiers of a run, as one list (tier_list.cpp): each line names the
// function that builds a tier from what it may use. The run loop and the
// metrics' counters go through this list and name no tier.
#pragma once

#include <memory>
#include <vector>

#include "sim/tier.hpp"

namespace arcmas {

class Assembly;
class CommandHistory;
class Recorder;
struct RunState;

/** What a tier may be built from. @p recorder and @p history may be null. */
struct TierSetting {
  Assembly& assembly;
  RunState& state;
  Recorder* recorder;
  CommandHistory* history;
};

/** Builds a tier, or returns null when the run has no use for it (a
 *  supervisory tier without a supervisor). Each tier's header declares one. */
using TierFactory = std::unique_ptr<Tier> (*)(const TierSetting& setting);

/** The run's tiers, in the list's order (which is also the order of their
 *  counters); the queue orders their events by (time, phase, declaration
 *  order), not by this list. */
std::vector<std::unique_ptr<Tier>> make_tiers(const TierSetting& setting);

}  // namespace arcmas
