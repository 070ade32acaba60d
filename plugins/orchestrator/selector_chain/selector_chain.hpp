/**
 * @file selector_chain.hpp
 * @brief An orchestrator that runs, per MV, an ordered chain of override
 *        selectors declared in its params.
 *
 * The network, its parsing and its evaluation live in SelectorNetwork
 * (../common/selector_network.hpp), shared with smart_chain; this plugin
 * evaluates it with the plain MIN/MAX rule and nothing else. record() keeps,
 * per stage, the element that last changed the value.
 */
#pragma once

#include <string>
#include <vector>

#include "arcmas/plugin.hpp"
#include "selector_network.hpp"

namespace arcmas::plugins {

class SelectorChain : public sdk::Orchestrator {
 public:
  SelectorChain(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override { return network_.describe(); }
  void arbitrate(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override {
    network_.evaluate(in, in.proposals, out);
  }
  nlohmann::json record() const override { return network_.record(); }
  /** record().dump(), written directly: the host asks for it at every
   *  change of a winner and every log period. */
  void write_record(std::string& out) const override { network_.write_record(out); }

  const std::vector<std::string>& elements() const { return network_.elements(); }

 private:
  SelectorNetwork network_;
};

}  // namespace arcmas::plugins
