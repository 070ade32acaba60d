#include "openai_compat.hpp"

#include "openai_compat_schema.hpp"

#include "pooled_exchange.hpp"

namespace arcmas::plugins {

namespace {

// Servers commonly read JSON numbers as doubles; beyond this a seed or a
// token count would not arrive as written.
constexpr std::int64_t kLargestExact = 9'000'000'000'000'000;

// The answer is choices[0].message.content.
std::optional<std::string> read_choice(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("choices") || !j["choices"].is_array() || j["choices"].empty())
    return std::nullopt;
  const auto& c0 = j["choices"][0];
  if (c0.is_object() && c0.contains("message") && c0["message"].is_object() &&
      c0["message"].contains("content") && c0["message"]["content"].is_string())
    return c0["message"]["content"].get<std::string>();
  return std::nullopt;
}

constexpr llm::WireFormat kWire{"/chat/completions", read_choice, "no choices[0].message.content",
                            llm::read_token_counts};

}  // namespace

OpenAiCompatBackend::OpenAiCompatBackend(const sdk::Params& params, const sdk::Context& context,
                                         sdk::Host& host)
    : host_(host) {
  pool_ = llm::open_endpoint_pool(params, "http://127.0.0.1:8080/v1");
  model_ = params.string("model");
  if (model_.empty()) throw sdk::ParamError(params.path("model"), "must not be empty");
  temperature_ = params.number("temperature", 0.0);
  if (temperature_ < 0) throw sdk::ParamError(params.path("temperature"), "must be >= 0");
  seed_ = params.integer("seed", static_cast<std::int64_t>(context.seed() & 0x7fffffffu),
                         -kLargestExact, kLargestExact);
  if (params.has("max_tokens")) max_tokens_ = params.integer("max_tokens", 0, 1, kLargestExact);
  cache_prompt_ = params.boolean("cache_prompt", true);
  if (params.has("api_key_env"))
    headers_.push_back("Authorization: Bearer " +
                       llm::api_key_from_env(params, "api_key_env", ""));
  policy_ = llm::read_http_policy(params);
}

nlohmann::json OpenAiCompatBackend::build_body(const nlohmann::json& request) const {
  nlohmann::json body = {{"model", model_},
                         {"messages", request.at("messages")},
                         {"temperature", temperature_}};
  if (seed_) body["seed"] = *seed_;
  if (max_tokens_)
    body["max_tokens"] = *max_tokens_;
  else if (request.contains("max_tokens"))
    body["max_tokens"] = request.at("max_tokens");
  if (request.contains("schema")) {
    body["response_format"] = {
        {"type", "json_schema"},
        {"json_schema",
         {{"name", request.value("schema_name", std::string("answer"))},
          {"schema", request.at("schema")},
          {"strict", true}}}};
  }
  if (cache_prompt_) body["cache_prompt"] = true;
  return body;
}

sdk::LlmBackend::Reply OpenAiCompatBackend::complete(const std::string& request_json) {
  const auto request = llm::parse_request(request_json);
  return llm::pooled_exchange(*pool_, kWire, headers_, build_body(request), policy_, request);
}

OpenAiCompatBackend::~OpenAiCompatBackend() {
  try {
    if (const std::string text = llm::pool_summary("openai_compat", *pool_); !text.empty()) host_.info(text);
  } catch (...) {
  }
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::OpenAiCompatBackend, "openai_compat", "0.1.0",
              openai_compat_param_schema)
