/**
 * @file pooled_exchange.hpp
 * @brief One request of an HTTP backend sent through its endpoint pool:
 *        a slot first, then the exchange, and on an endpoint's failure the
 *        same request to another endpoint of the pool.
 *
 * The backends (openai_compat, anthropic) differ only in their wire format:
 * the path after each endpoint's base URL, the body, and how an answer and
 * its token counts are read. Everything about slots, failover and what the
 * reply says of them lives here, once.
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/plugin.hpp"
#include "endpoint_pool.hpp"
#include "llm_http.hpp"

namespace arcmas::plugins::llm {

/** How one wire format is spoken over a pool: plain pointers, so that a
 *  backend's format is a constant with nothing to construct at load time. */
struct WireFormat {
  const char* path;      ///< appended to an endpoint's base URL, e.g. "/messages"
  std::optional<std::string> (*read)(const nlohmann::json& response);  ///< the model's text from a 2xx answer
  const char* expected;  ///< what an answer @c read cannot use lacked, for the error
  void (*tokens)(const nlohmann::json& response, sdk::LlmBackend::Reply& reply);  ///< the prompt's token counts
};

/**
 * Send @p body for the host's @p request through @p pool. A slot is taken
 * before each attempt (waits bounded by the pool's max_queue_wait_s); the
 * request's deadline (its timeout_s) counts from the first send, not from
 * the wait. An endpoint that fails in transport, cannot be connected within
 * the deadline, or answers HTTP 5xx is marked down and the request goes to
 * another endpoint with the time left; with another endpoint still to ask,
 * a failing one gets no retries of its own. An answer that arrived (even a
 * malformed one, or an HTTP 4xx) is never sent again.
 *
 * The reply names the endpoint that gave its outcome, the summed waits for
 * slots (queue_wait_s), and sums attempts and latencies over the endpoints
 * asked. No slot in time is a timeout with attempts 0.
 */
sdk::LlmBackend::Reply pooled_exchange(EndpointPool& pool, const WireFormat& wire,
                                       const std::vector<std::string>& headers, const nlohmann::json& body,
                                       const HttpPolicy& policy, const nlohmann::json& request);

/** What @p pool saw, for the run's log at the backend's end: requests, waits
 *  for a slot, whose budget, and for a pool of several what each endpoint
 *  answered and how many requests went again to another. Empty when no
 *  request was made. @p plugin begins the text. */
std::string pool_summary(const std::string& plugin, const EndpointPool& pool);

}  // namespace arcmas::plugins::llm
