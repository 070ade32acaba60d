/**
 * @file quadtank_pi.hpp
 * @brief The quadruple tank's decentralised PI control with overflow
 *        overrides, hard-coded in one controller.
 *
 * Per pump v1, v2 (in the plant's input order):
 *
 *   u  = loop                  (the PI loop on the lower tank paired with it)
 *   u  = MIN(u, guard)         (the PI override keeping an upper tank below its limit)
 *   v  = clip(u, v_min, v_max) (the pump's range, from the plant)
 *
 * Which level each pump's loop holds, and which upper tank its guard
 * watches, are parameters: the pairing differs between the operating points.
 * The MIN takes the guard only if it is strictly smaller, the clip is a
 * conditioning stage reported beside the winner, and both blocks are the
 * PiBlock the "pi" operator runs; so the same structure declared as pi
 * agents and a selector_chain gives byte-identical trajectories.
 */
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "arcmas/plugin.hpp"
#include "pi_block.hpp"

namespace arcmas::plugins {

class QuadtankPi : public sdk::Controller {
 public:
  /** The blocks of one pump, in the order of describe()'s elements. */
  enum Block { kLoop,
               kGuard,
               kBlocks };
  static constexpr std::array<const char*, 2> kPumps{"v1", "v2"};

  QuadtankPi(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  void step(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override;
  nlohmann::json record() const override;

  const PiBlock& block(std::size_t pump, Block b) const { return pumps_[pump].pi[b]; }

 private:
  struct Pump {
    std::array<PiBlock, kBlocks> pi;
    std::array<PiSetpoint, kBlocks> sp;
    std::array<std::size_t, kBlocks> cv{};
    std::array<std::string, kBlocks> name;
    std::size_t mv{0};  // position in the output arrays
    double lo{0.0}, hi{0.0};
    int winner{0};    // element index
    int clipped{-1};  // the clip's element index when it changed the value
  };
  std::array<Pump, 2> pumps_;
  std::size_t n_mv_{2};
  int clip_element_{2 * kBlocks};
};

}  // namespace arcmas::plugins
