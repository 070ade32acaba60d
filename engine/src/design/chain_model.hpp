// The linear model the chain check's model rules read (gain-sign,
// mv-moves-cv, rate-vs-tau): the scenario's plant at its initial state
// (t = 0, as a run starts), linearised without its actuator lags; per
// (MV, CV) pair of the agents, G(0) and the time its step response first
// reaches 63.2 % of its change (design/linear_model.hpp).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "design/chain_check.hpp"
#include "design/chain_facts.hpp"

namespace arcmas::design {

/** The model, or none with @p why saying what the plant could not give
 *  (no steady-state gain at that point: a singular A). The scenario is
 *  read as `design analyse` reads it; a bad one is a ConfigError. */
std::optional<ChainLinearModel> chain_model(const std::filesystem::path& scenario, const ChainFacts& facts,
                                            std::string& why);

}  // namespace arcmas::design
