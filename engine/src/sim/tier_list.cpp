#include "sim/tier_list.hpp"

#include "sim/arbitration_tier.hpp"
#include "sim/disturbance_tier.hpp"
#include "sim/operator_tier.hpp"
#include "sim/record_tier.hpp"
#include "sim/sample_tier.hpp"
#include "sim/supervisor_tier.hpp"

namespace arcmas {

namespace {

// One line per tier, in the order they were written.
constexpr TierFactory kTiers[] = {
    make_disturbance_tier,
    make_sample_tier,
    make_supervisor_tier,
    make_operator_tier,
    make_arbitration_tier,
    make_record_tier,
};

}  // namespace

std::vector<std::unique_ptr<Tier>> make_tiers(const TierSetting& setting) {
  std::vector<std::unique_ptr<Tier>> tiers;
  for (TierFactory make : kTiers)
    if (auto tier = make(setting)) tiers.push_back(std::move(tier));
  return tiers;
}

}  // namespace arcmas
