/**
 * @file cowbarn_arc.hpp
 * @brief Architecture A: the paper's six PI loops and their selector chain
 *        in one monolithic controller.
 *
 *   u  = u0
 *   u  = MIN(u, tc_5)
 *   u  = MAX(u, cc_1000, tc_20)
 *   u  = MIN(u, tc_0)
 *   u  = MAX(u, cc_3000)
 *   u1 = clip(u, u_min, u_max)          (fan)
 *   u2 = clip(tc_heater, u_min, u_max)  (heater)
 *
 * A MIN/MAX stage takes a candidate only if it is strictly smaller/larger,
 * and the clip is a conditioning stage, reported beside the winning loop
 * when it changes the value; this is exactly the rule of
 * the selector_chain orchestrator, and the PI blocks are the ones the "pi"
 * operator runs, so both architectures give byte-identical trajectories.
 */
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "arcmas/plugin.hpp"
#include "pi_block.hpp"

namespace arcmas::plugins {

class CowbarnArc : public sdk::Controller {
 public:
  /** The loops, in the order of describe()'s elements 1..6. */
  enum Loop { kTc5,
              kCc1000,
              kTc20,
              kTc0,
              kCc3000,
              kTcHeater,
              kLoops };
  /** Element indices reported as winners. */
  enum Element { kU0 = 0,
                 kClip = 7 };
  static constexpr std::array<const char*, kLoops> kLoopNames{
      "tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"};

  CowbarnArc(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  void step(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override;
  nlohmann::json record() const override;
  std::string record_text() const override;
  void write_record(std::string& out) const override;

  const PiBlock& loop(Loop k) const { return pi_[k]; }

 private:
  std::array<PiBlock, kLoops> pi_;
  std::array<PiSetpoint, kLoops> sp_;
  std::array<std::size_t, kLoops> cv_{};
  std::size_t u0_{0};
  double u_min_{0.0}, u_max_{100.0};
  std::size_t fan_mv_{0}, heater_mv_{1};  // positions of u1 and u2 in the output
  std::size_t n_mv_{2};
  int winner_fan_{kU0}, winner_heater_{kTcHeater + 1};
  int clipped_fan_{-1}, clipped_heater_{-1};  // kClip when the clip changed the value
};

}  // namespace arcmas::plugins
