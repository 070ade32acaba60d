/**
 * @file anthropic.hpp
 * @brief The "anthropic" LLM backend: POST {base_url}/messages, forcing one
 *        tool call whose input schema is the operator's answer schema.
 *
 * Like openai_compat it sends through an endpoint pool (one base URL, a
 * list of them, or endpoints with a budget each; the campaign's request
 * broker when a sweep or compare runs it), see endpoint_pool.hpp and
 * pooled_exchange.hpp.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/plugin.hpp"
#include "endpoint_pool.hpp"
#include "llm_http.hpp"

namespace arcmas::plugins {

class AnthropicBackend : public sdk::LlmBackend {
 public:
  AnthropicBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  /** Logs what the endpoints answered and how long requests waited for a slot. */
  ~AnthropicBackend() override;

  /** Thread-safe: the configuration is read only, the pool locks its own. */
  Reply complete(const std::string& request_json) override;

  /** The Messages API body sent for @p request. */
  nlohmann::json build_body(const nlohmann::json& request) const;
  /** The first endpoint's messages URL. */
  std::string url() const { return url_of(0); }
  std::string url_of(std::size_t endpoint) const { return pool_->endpoints().at(endpoint).base_url + "/messages"; }
  const llm::EndpointPool& pool() const { return *pool_; }

  /** The prompt's token counts of a Messages API answer, into @p reply:
   *  usage.input_tokens (evaluated, neither read from nor written to the
   *  cache), cache_read_input_tokens (read from the prompt cache) and
   *  cache_creation_input_tokens (written to it) are three disjoint parts,
   *  so the prompt's tokens are their sum and the cached ones the first
   *  cache count. An absent or null cache count adds nothing (and leaves
   *  the cached count unset); a count that is not a whole non-negative
   *  number, or no input_tokens, gives no counts at all. */
  static void read_token_counts(const nlohmann::json& response, Reply& reply);

 private:
  sdk::Host host_;  // a copy: the host's table outlives the backend, a test's Host object may not
  std::unique_ptr<llm::EndpointPool> pool_;
  std::string model_;
  double temperature_{0.0};
  std::optional<std::int64_t> max_tokens_;
  std::vector<std::string> headers_;
  llm::HttpPolicy policy_;
};

}  // namespace arcmas::plugins
