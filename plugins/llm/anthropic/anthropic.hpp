/**
 * @file anthropic.hpp
 * @brief The "anthropic" LLM backend: POST {base_url}/messages, forcing one
 *        tool call whose input schema is the operator's answer schema.
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/plugin.hpp"
#include "llm_http.hpp"

namespace arcmas::plugins {

class AnthropicBackend : public sdk::LlmBackend {
 public:
  AnthropicBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  /** Thread-safe: only reads the configuration. */
  Reply complete(const std::string& request_json) override;

  /** The Messages API body sent for @p request. */
  nlohmann::json build_body(const nlohmann::json& request) const;
  const std::string& url() const { return url_; }

 private:
  std::string url_;
  std::string model_;
  double temperature_{0.0};
  std::optional<std::int64_t> max_tokens_;
  std::vector<std::string> headers_;
  llm::HttpPolicy policy_;
};

}  // namespace arcmas::plugins
