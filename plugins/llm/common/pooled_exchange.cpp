#include "pooled_exchange.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>

namespace arcmas::plugins::llm {

namespace {

// A failure that says the endpoint, not the request, is at fault: another
// server of the pool may answer.
bool endpoint_failed(const sdk::LlmBackend::Reply& r) {
  if (r.ok || !r.reason) return false;
  if (*r.reason == sdk::llm::kTransport) return true;
  if (*r.reason == sdk::llm::kTimeout && r.error.rfind("timeout: no connection", 0) == 0) return true;
  return *r.reason == sdk::llm::kHttpStatus && r.error.rfind("http_status: HTTP 5", 0) == 0;
}

// The request with its timeout_s lowered to what is left of @p deadline.
nlohmann::json with_time_left(nlohmann::json request, std::chrono::steady_clock::time_point deadline) {
  const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
  request["timeout_s"] = std::max(0.0, left);
  return request;
}

}  // namespace

sdk::LlmBackend::Reply pooled_exchange(EndpointPool& pool, const WireFormat& wire,
                                       const std::vector<std::string>& headers, const nlohmann::json& body,
                                       const HttpPolicy& policy, const nlohmann::json& request) {
  // A slot first: the request's deadline counts from when it is sent, so a
  // wait for the campaign's budget does not eat the poll's time.
  std::vector<bool> tried(pool.size(), false);
  std::optional<std::chrono::steady_clock::time_point> deadline;
  double waited_s = 0;
  unsigned attempts = 0;
  double latency_s = 0;
  sdk::LlmBackend::Reply last;
  for (std::size_t round = 0; round < pool.size(); ++round) {
    std::string why;
    auto lease = pool.acquire(tried, why);
    if (!lease) {
      if (round > 0) break;  // the last endpoint's failure says more
      last.reason = sdk::llm::kTimeout;
      last.error = "timeout: " + why;
      last.attempts = 0;
      break;
    }
    waited_s += lease->waited_s();
    const std::size_t e = lease->index();
    tried[e] = true;
    if (!deadline) deadline = request_deadline(request);
    const bool others_left = std::find(tried.begin(), tried.end(), false) != tried.end();
    // With another server to ask, a failing one gets no retries of its own.
    HttpPolicy this_policy = policy;
    if (others_left) this_policy.retries = 0;
    if (round > 0) pool.count_failover();
    const std::string& base_url = pool.endpoints()[e].base_url;
    last = exchange(base_url + wire.path, headers, body, this_policy,
                    deadline ? with_time_left(request, *deadline) : request, wire.read, wire.expected,
                    wire.tokens ? TokenReader(wire.tokens) : TokenReader());
    attempts += last.attempts;
    latency_s += last.latency_s;
    last.endpoint = base_url;
    if (!endpoint_failed(last)) {
      pool.count_answer(e);
      break;
    }
    pool.mark_down(e);
    if (deadline && std::chrono::steady_clock::now() >= *deadline) break;
  }
  last.attempts = attempts;
  last.latency_s = latency_s;
  last.queue_wait_s = waited_s;
  return last;
}

std::string pool_summary(const std::string& plugin, const EndpointPool& pool) {
  const PoolCounts c = pool.counts();
  if (c.requests == 0) return {};
  std::string text = plugin + ": " + std::to_string(c.requests) + " requests, " + std::to_string(c.queued) +
                     " waited for a slot";
  if (c.queued > 0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (mean %.3g s, longest %.3g s)", c.wait_s / static_cast<double>(c.queued),
                  c.longest_wait_s);
    text += buf;
  }
  if (c.gave_up > 0) text += ", " + std::to_string(c.gave_up) + " gave up waiting (max_queue_wait_s)";
  text += pool.shared() ? "; the budget shared with the campaign's other runs" : "; the budget this run's own";
  if (pool.size() > 1) {
    text += "; answered:";
    for (std::size_t i = 0; i < pool.size(); ++i)
      text += (i ? ", " : " ") + pool.endpoints()[i].base_url + " " + std::to_string(c.answered[i]);
    text += "; " + std::to_string(c.failovers) + " sent again to another endpoint";
  }
  return text;
}

}  // namespace arcmas::plugins::llm
