#include "anthropic.hpp"

#include <cmath>

#include "anthropic_schema.hpp"
#include "pooled_exchange.hpp"

namespace arcmas::plugins {

namespace {

constexpr std::int64_t kDefaultMaxTokens = 1024;  // the API requires a value

// The answer is the input of the first tool_use block: a string (sent by
// some gateways) verbatim, anything else as compact JSON.
std::optional<std::string> read_tool_input(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("content") || !j["content"].is_array()) return std::nullopt;
  for (const auto& block : j["content"]) {
    if (!block.is_object() || block.value("type", std::string{}) != "tool_use") continue;
    if (!block.contains("input")) return std::nullopt;
    const auto& input = block["input"];
    return input.is_string() ? input.get<std::string>() : input.dump();
  }
  return std::nullopt;
}

constexpr llm::WireFormat kWire{"/messages", read_tool_input, "no tool_use block with an input",
                                AnthropicBackend::read_token_counts};

}  // namespace

AnthropicBackend::AnthropicBackend(const sdk::Params& params, const sdk::Context&, sdk::Host& host)
    : host_(host) {
  pool_ = llm::open_endpoint_pool(params, "https://api.anthropic.com/v1");
  model_ = params.string("model");
  if (model_.empty()) throw sdk::ParamError(params.path("model"), "must not be empty");
  temperature_ = params.number("temperature", 0.0);
  if (temperature_ < 0 || temperature_ > 1)
    throw sdk::ParamError(params.path("temperature"), "must lie in [0, 1]");
  if (params.has("max_tokens")) {
    const double v = params.number("max_tokens");
    if (v < 1 || v != std::floor(v) || v > 1e9)
      throw sdk::ParamError(params.path("max_tokens"), "expected a whole number >= 1");
    max_tokens_ = static_cast<std::int64_t>(v);
  }
  const std::string version = params.string("anthropic_version", "2023-06-01");
  if (version.empty())
    throw sdk::ParamError(params.path("anthropic_version"), "must not be empty");
  if (llm::has_control_character(version))
    throw sdk::ParamError(params.path("anthropic_version"), "contains a control character");
  headers_.push_back("x-api-key: " +
                     llm::api_key_from_env(params, "api_key_env", "ANTHROPIC_API_KEY"));
  headers_.push_back("anthropic-version: " + version);
  policy_ = llm::read_http_policy(params);
}

nlohmann::json AnthropicBackend::build_body(const nlohmann::json& request) const {
  // System messages become system text blocks; the prompt-cache breakpoint
  // goes on the last one, so the whole (stable) system prompt is cached.
  nlohmann::json system = nlohmann::json::array();
  nlohmann::json messages = nlohmann::json::array();
  for (const auto& m : request.at("messages")) {
    const std::string role = m.value("role", std::string{});
    if (role == "system") {
      system.push_back({{"type", "text"}, {"text", m.value("content", std::string{})}});
    } else {
      messages.push_back({{"role", role}, {"content", m.at("content")}});
    }
  }
  if (!system.empty()) system.back()["cache_control"] = {{"type", "ephemeral"}};

  std::int64_t max_tokens = kDefaultMaxTokens;
  if (max_tokens_)
    max_tokens = *max_tokens_;
  else if (request.contains("max_tokens") && request.at("max_tokens").is_number_integer())
    max_tokens = request.at("max_tokens").get<std::int64_t>();

  const std::string tool = request.value("schema_name", std::string("operator_output"));
  nlohmann::json input_schema =
      request.contains("schema") ? request.at("schema") : nlohmann::json{{"type", "object"}};

  nlohmann::json body = {{"model", model_},
                         {"max_tokens", max_tokens},
                         {"temperature", temperature_},
                         {"messages", messages},
                         {"tools",
                          {{{"name", tool},
                            {"description", request.value("tool_description", std::string("Return the operator decision."))},
                            {"input_schema", input_schema}}}},
                         {"tool_choice", {{"type", "tool"}, {"name", tool}}}};
  if (!system.empty()) body["system"] = system;
  return body;
}

sdk::LlmBackend::Reply AnthropicBackend::complete(const std::string& request_json) {
  const auto request = llm::parse_request(request_json);
  return llm::pooled_exchange(*pool_, kWire, headers_, build_body(request), policy_, request);
}

void AnthropicBackend::read_token_counts(const nlohmann::json& response, Reply& reply) {
  if (!response.is_object()) return;
  const auto usage = response.find("usage");
  if (usage == response.end() || !usage->is_object()) return;
  // nullopt: not a count; a value: the count, 0 when absent or null. No
  // prompt has 2^50 tokens: a larger number is not a count, and the sum of
  // three counts cannot overflow.
  auto part = [&](const char* key) -> std::optional<std::int64_t> {
    const auto it = usage->find(key);
    if (it == usage->end() || it->is_null()) return 0;
    if (!it->is_number_integer()) return std::nullopt;
    const auto n = it->get<std::int64_t>();
    if (n < 0 || n > (std::int64_t{1} << 50)) return std::nullopt;
    return n;
  };
  const auto input = usage->find("input_tokens");
  if (input == usage->end() || input->is_null()) return;
  const auto evaluated = part("input_tokens");
  const auto read = part("cache_read_input_tokens");
  const auto written = part("cache_creation_input_tokens");
  if (!evaluated || !read || !written) return;
  reply.prompt_tokens = *evaluated + *read + *written;
  if (const auto r = usage->find("cache_read_input_tokens"); r != usage->end() && !r->is_null())
    reply.cached_tokens = *read;
}

AnthropicBackend::~AnthropicBackend() {
  try {
    if (const std::string text = llm::pool_summary("anthropic", *pool_); !text.empty()) host_.info(text);
  } catch (...) {
  }
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::AnthropicBackend, "anthropic", "0.1.0", anthropic_param_schema)
