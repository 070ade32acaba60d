/**
 * @file llm_http.hpp
 * @brief What the HTTP backends (openai_compat, anthropic) share: one JSON
 *        POST with bounded timeouts and retries on transport failures only.
 *
 * Every call uses its own curl easy handle, so any number of threads may
 * post at once. Nothing here keeps mutable state apart from the one-time
 * curl_global_init.
 */
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/params.hpp"
#include "arcmas/plugin.hpp"

namespace arcmas::plugins::llm {

/** Default of max_response_bytes: 1 MiB. */
inline constexpr std::size_t kDefaultMaxResponseBytes = std::size_t{1} << 20;

/** Timeouts, retry policy and answer size cap of one backend instance. */
struct HttpPolicy {
  double connect_timeout_s{2.0};                             ///< bound on establishing the connection
  double read_timeout_s{30.0};                               ///< bound on one whole attempt (connect, send, wait, read)
  unsigned retries{2};                                       ///< extra attempts after a transport failure
  double backoff_s{0.2};                                     ///< wait before the first retry, doubled for each further one
  std::size_t max_response_bytes{kDefaultMaxResponseBytes};  ///< a longer body is cut off and fails as too_large
};

/** Read connect_timeout_s, read_timeout_s, retries, backoff_s and
 *  max_response_bytes from @p params. */
HttpPolicy read_http_policy(const sdk::Params& params);

/** The outcome of post_json(). */
struct HttpOutcome {
  bool ok{false};                                 ///< a 2xx answer arrived; its body is in @c body
  long status{0};                                 ///< last HTTP status received (0 if none)
  std::string body;                               ///< last response body received (at most max_response_bytes)
  std::string error;                              ///< why it failed, when !ok
  sdk::llm::Reason reason{sdk::llm::kTransport};  ///< the reason of @c error, when !ok
  bool too_large{false};                          ///< the body outgrew max_response_bytes; @c error starts with "too_large"
  unsigned attempts{0};                           ///< requests sent, retries included
};

/**
 * POST @p body (JSON) to @p url with the extra @p headers ("Name: value").
 * Retries (with back-off) connection failures, connect timeouts, dropped
 * connections, HTTP 429 and HTTP 5xx, but never past @p deadline. Any other
 * HTTP status, and a timeout while waiting for the answer, fail at once.
 */
HttpOutcome post_json(const std::string& url, const std::vector<std::string>& headers,
                      const std::string& body, const HttpPolicy& policy,
                      std::optional<std::chrono::steady_clock::time_point> deadline);

/** The deadline a request's optional "timeout_s" sets, counted from now. */
std::optional<std::chrono::steady_clock::time_point> request_deadline(
    const nlohmann::json& request);

/** The human-readable message inside an error body (OpenAI, Anthropic or
 *  Ollama style), else the body itself, shortened. */
std::string server_message(const std::string& body);

/** @p text cut to at most @p n bytes, with "..." when cut. */
std::string shorten(const std::string& text, std::size_t n);

/** The value of the environment variable named by the param @p key (or
 *  @p fallback_name); ParamError on @p key when it is unset or empty, or
 *  holds a control character (the message names the variable, never its
 *  value). */
std::string api_key_from_env(const sdk::Params& params, const std::string& key,
                             const std::string& fallback_name);

/** True if @p text holds a byte that may not appear in an HTTP header
 *  value (C0 controls, CR and LF among them, and DEL). */
bool has_control_character(std::string_view text);

/** Parse the request document the host passes; throws on malformed JSON
 *  or when "messages" is missing. */
nlohmann::json parse_request(const std::string& request_json);

/** What a wire format reads from a 2xx answer: the model's raw text, or
 *  nullopt when the answer is not shaped as that format promises. */
using AnswerReader = std::function<std::optional<std::string>(const nlohmann::json& response)>;

/** What a wire format reads of the prompt's token counts from a parsed
 *  answer into a reply (leaving unset what the answer does not give). */
using TokenReader = std::function<void(const nlohmann::json& response, sdk::LlmBackend::Reply& reply)>;

/** The prompt's token counts a server's answer carries, into @p reply:
 *  the OpenAI-style "usage" (prompt_tokens, and of them
 *  prompt_tokens_details.cached_tokens, as vLLM and newer llama.cpp servers
 *  send them), else llama.cpp's "timings" (prompt_n evaluated, cache_n
 *  taken from the prompt cache: prompt_n + cache_n in all). A count the
 *  answer does not give stays unset. */
void read_token_counts(const nlohmann::json& response, sdk::LlmBackend::Reply& reply);

/** One exchange of an HTTP backend: post @p body (built from the host's
 *  @p request, whose timeout_s bounds everything) and read the answer.
 *  Transport failures (after the policy's retries) and answers @p read
 *  cannot use become errors; an answer that arrived is never retried. Each
 *  error begins with its fall-through reason (transport, timeout,
 *  http_status, malformed_json for a 2xx answer @p read cannot use, or
 *  too_large) and a colon. The reply's latency is the exchange's wall time.
 *  A too_large answer's reply text holds the part of the body that was
 *  read. The reply has the answer's token counts, as @p tokens reads them
 *  (by default the OpenAI-style read_token_counts). @p expected says, in an
 *  error, what the answer lacked. */
sdk::LlmBackend::Reply exchange(const std::string& url, const std::vector<std::string>& headers,
                                const nlohmann::json& body, const HttpPolicy& policy,
                                const nlohmann::json& request, const AnswerReader& read,
                                const std::string& expected,
                                const TokenReader& tokens = TokenReader(read_token_counts));

}  // namespace arcmas::plugins::llm
