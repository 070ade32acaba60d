/**
 * @file openai_compat.hpp
 * @brief The "openai_compat" LLM backend: POST {base_url}/chat/completions
 *        with a JSON-schema response format (llama-server, vLLM, Ollama, ...).
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "arcmas/plugin.hpp"
#include "llm_http.hpp"

namespace arcmas::plugins {

class OpenAiCompatBackend : public sdk::LlmBackend {
 public:
  OpenAiCompatBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  /** Thread-safe: only reads the configuration. */
  Reply complete(const std::string& request_json) override;

  /** The chat/completions body sent for @p request. */
  nlohmann::json build_body(const nlohmann::json& request) const;
  const std::string& url() const { return url_; }

 private:
  std::string url_;
  std::string model_;
  double temperature_{0.0};
  std::optional<std::int64_t> seed_;
  std::optional<std::int64_t> max_tokens_;
  bool cache_prompt_{true};
  std::vector<std::string> headers_;
  llm::HttpPolicy policy_;
};

}  // namespace arcmas::plugins
