#include "selector_chain.hpp"

#include "selector_chain_schema.hpp"

namespace arcmas::plugins {

SelectorChain::SelectorChain(const sdk::Params& params, const sdk::Context& context,
                             sdk::Host& host)
    : network_(params, context, host, "selector_chain") {}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::SelectorChain, "selector_chain", "0.1.0",
              selector_chain_param_schema)
