/**
 * @file openai_compat.hpp
 * @brief The "openai_compat" LLM backend: POST {base_url}/chat/completions
 *        with a JSON-schema response format (llama-server, vLLM, Ollama, ...).
 */
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "arcmas/plugin.hpp"
#include "endpoint_pool.hpp"
#include "llm_http.hpp"

namespace arcmas::plugins {

class OpenAiCompatBackend : public sdk::LlmBackend {
 public:
  OpenAiCompatBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  /** Logs what the endpoints answered and how long requests waited for a slot. */
  ~OpenAiCompatBackend() override;

  /** Thread-safe: the configuration is read only, the pool locks its own. */
  Reply complete(const std::string& request_json) override;

  /** The chat/completions body sent for @p request. */
  nlohmann::json build_body(const nlohmann::json& request) const;
  /** The first endpoint's chat/completions URL. */
  std::string url() const { return url_of(0); }
  std::string url_of(std::size_t endpoint) const { return pool_->endpoints().at(endpoint).base_url + "/chat/completions"; }
  const llm::EndpointPool& pool() const { return *pool_; }

 private:
  sdk::Host host_;  // a copy: the host's table outlives the backend, a test's Host object may not
  std::unique_ptr<llm::EndpointPool> pool_;
  std::string model_;
  double temperature_{0.0};
  std::optional<std::int64_t> seed_;
  std::optional<std::int64_t> max_tokens_;
  bool cache_prompt_{true};
  std::vector<std::string> headers_;
  llm::HttpPolicy policy_;
};

}  // namespace arcmas::plugins
