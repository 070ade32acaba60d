#include "llm_http.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <curl/curl.h>

#include "arcmas/toolkit/bounded_json.hpp"

namespace arcmas::plugins::llm {

namespace {

using Clock = std::chrono::steady_clock;

void global_init_once() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

/** Where the write callback puts the body, and how much it may hold. */
struct BodySink {
  std::string* body;
  std::size_t cap;
  bool over{false};
};

std::size_t append_body(char* data, std::size_t size, std::size_t n, void* user) {
  auto* sink = static_cast<BodySink*>(user);
  const std::size_t len = size * n;
  const std::size_t room = sink->cap - std::min(sink->cap, sink->body->size());
  if (len > room) {
    // Keep what fits, then stop: a short count aborts the transfer.
    sink->body->append(data, room);
    sink->over = true;
    return 0;
  }
  sink->body->append(data, len);
  return len;
}

/** The value of a "Retry-After: <seconds>" header line, if it is one. */
std::size_t read_header(char* data, std::size_t size, std::size_t n, void* user) {
  const std::size_t len = size * n;
  std::string_view line(data, len);
  constexpr std::string_view name = "retry-after:";
  if (line.size() > name.size()) {
    bool match = true;
    for (std::size_t i = 0; i < name.size() && match; ++i)
      match = std::tolower(static_cast<unsigned char>(line[i])) == name[i];
    if (match) {
      std::string value(line.substr(name.size()));
      while (!value.empty() && std::isspace(static_cast<unsigned char>(value.back()))) value.pop_back();
      std::size_t b = 0;
      while (b < value.size() && std::isspace(static_cast<unsigned char>(value[b]))) ++b;
      value = value.substr(b);
      // Only the delay-seconds form; an HTTP-date is ignored.
      if (!value.empty() && value.size() <= 9 &&
          std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; }))
        *static_cast<std::optional<double>*>(user) = std::stod(value);
    }
  }
  return len;
}

long to_ms(double seconds) {
  const double ms = std::ceil(seconds * 1000.0);
  return ms < 1.0 ? 1L : static_cast<long>(std::min(ms, 1e9));
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g s", s);
  return buf;
}

/** One request on its own easy handle. */
struct Attempt {
  enum class Result { answer,
                      http_retry,
                      http_fail,
                      transport_retry,
                      transport_fail };
  Result result{Result::transport_fail};
  long status{0};
  std::string body;
  std::string error;
  sdk::llm::Reason reason{sdk::llm::kTransport};
  bool too_large{false};
  std::optional<double> retry_after_s;  ///< a Retry-After header, in seconds
};

Attempt attempt_once(const std::string& url, const std::vector<std::string>& headers,
                     const std::string& body, double connect_s, double total_s,
                     bool capped_by_deadline, std::size_t max_bytes) {
  Attempt a;
  CURL* curl = curl_easy_init();
  if (!curl) {
    a.error = "cannot create a curl handle";
    return a;
  }
  curl_slist* list = nullptr;
  list = curl_slist_append(list, "Content-Type: application/json");
  list = curl_slist_append(list, "Accept: application/json");
  list = curl_slist_append(list, "Expect:");  // no 100-continue round trip
  for (const auto& h : headers) list = curl_slist_append(list, h.c_str());

  char errbuf[CURL_ERROR_SIZE] = {0};
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, list);
  curl_easy_setopt(curl, CURLOPT_POST, 1L);
  curl_easy_setopt(curl, CURLOPT_POSTFIELDS, body.data());
  curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, &append_body);
  BodySink sink{&a.body, max_bytes};
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &sink);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, &read_header);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &a.retry_after_s);
  curl_easy_setopt(curl, CURLOPT_ERRORBUFFER, errbuf);
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);  // required with several threads
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, to_ms(std::min(connect_s, total_s)));
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, to_ms(total_s));
  // A local server is always reached directly, whatever proxy the
  // environment configures for the outside world.
  curl_easy_setopt(curl, CURLOPT_NOPROXY, "127.0.0.1,localhost,::1");
  curl_easy_setopt(curl, CURLOPT_FOLLOWLOCATION, 0L);

  const CURLcode rc = curl_easy_perform(curl);
  curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &a.status);
  curl_off_t connect_us = 0;
  curl_easy_getinfo(curl, CURLINFO_CONNECT_TIME_T, &connect_us);
  curl_slist_free_all(list);
  curl_easy_cleanup(curl);

  const std::string why = errbuf[0] ? std::string(errbuf) : curl_easy_strerror(rc);
  if (sink.over) {
    // Not retried: the same question would bring the same flood.
    a.too_large = true;
    a.reason = sdk::llm::kTooLarge;
    a.error = "too_large: the answer from " + url + " (HTTP " + std::to_string(a.status) +
              ") exceeds max_response_bytes (" + std::to_string(max_bytes) +
              " bytes); reading stopped there";
    a.result = Attempt::Result::transport_fail;
    return a;
  }
  if (rc == CURLE_OK) {
    if (a.status >= 200 && a.status < 300) {
      a.result = Attempt::Result::answer;
      return a;
    }
    a.reason = sdk::llm::kHttpStatus;
    a.error = "http_status: HTTP " + std::to_string(a.status) + " from " + url + ": " + server_message(a.body);
    a.result = (a.status == 429 || a.status >= 500) ? Attempt::Result::http_retry
                                                    : Attempt::Result::http_fail;
    return a;
  }
  switch (rc) {
    case CURLE_COULDNT_CONNECT:
      a.error = "transport: cannot connect to " + url + ": " + why;
      a.result = Attempt::Result::transport_retry;
      break;
    case CURLE_OPERATION_TIMEDOUT:
      a.reason = sdk::llm::kTimeout;
      if (connect_us == 0) {
        a.error = "timeout: no connection to " + url + " within " +
                  seconds_text(std::min(connect_s, total_s));
        a.result = Attempt::Result::transport_retry;
      } else {
        a.error = "timeout: no answer from " + url + " within " + seconds_text(total_s) +
                  (capped_by_deadline ? " (the request deadline)" : " (read_timeout_s)");
        a.result = Attempt::Result::transport_fail;
      }
      break;
    case CURLE_GOT_NOTHING:
    case CURLE_SEND_ERROR:
    case CURLE_RECV_ERROR:
    case CURLE_PARTIAL_FILE:
      a.error = "transport: connection to " + url + " dropped: " + why;
      a.result = Attempt::Result::transport_retry;
      break;
    default:
      a.error = "transport: request to " + url + " failed: " + why;
      a.result = Attempt::Result::transport_fail;
      break;
  }
  return a;
}

double seconds_until(Clock::time_point t) {
  return std::chrono::duration<double>(t - Clock::now()).count();
}

}  // namespace

HttpPolicy read_http_policy(const sdk::Params& params) {
  HttpPolicy p;
  p.connect_timeout_s = params.positive("connect_timeout_s", p.connect_timeout_s);
  p.read_timeout_s = params.positive("read_timeout_s", p.read_timeout_s);
  const double retries = params.number("retries", p.retries);
  if (retries < 0 || retries > 100 || retries != std::floor(retries))
    throw sdk::ParamError(params.path("retries"), "expected a whole number between 0 and 100");
  p.retries = static_cast<unsigned>(retries);
  p.backoff_s = params.number("backoff_s", p.backoff_s);
  if (!(p.backoff_s >= 0)) throw sdk::ParamError(params.path("backoff_s"), "must be >= 0");
  const double max_bytes =
      params.number("max_response_bytes", static_cast<double>(p.max_response_bytes));
  if (!(max_bytes >= 1) || max_bytes > 1e12 || max_bytes != std::floor(max_bytes))
    throw sdk::ParamError(params.path("max_response_bytes"),
                          "expected a whole number of bytes between 1 and 1e12");
  p.max_response_bytes = static_cast<std::size_t>(max_bytes);
  return p;
}

HttpOutcome post_json(const std::string& url, const std::vector<std::string>& headers,
                      const std::string& body, const HttpPolicy& policy,
                      std::optional<Clock::time_point> deadline) {
  global_init_once();
  HttpOutcome out;
  double backoff = policy.backoff_s;
  const unsigned max_attempts = policy.retries + 1;
  for (unsigned n = 1; n <= max_attempts; ++n) {
    double budget = policy.read_timeout_s;
    bool capped = false;
    if (deadline) {
      const double left = seconds_until(*deadline);
      if (left < 0.001) {
        if (out.attempts == 0) {
          out.error = "timeout: the request deadline had already passed";
          out.reason = sdk::llm::kTimeout;
        }
        return out;
      }
      if (left < budget) budget = left, capped = true;
    }
    Attempt a = attempt_once(url, headers, body, policy.connect_timeout_s, budget, capped,
                             policy.max_response_bytes);
    out.attempts = n;
    out.status = a.status;
    out.body = std::move(a.body);
    out.error = std::move(a.error);
    out.reason = a.reason;
    out.too_large = a.too_large;
    if (a.result == Attempt::Result::answer) {
      out.ok = true;
      out.error.clear();
      return out;
    }
    if (a.result == Attempt::Result::http_fail || a.result == Attempt::Result::transport_fail)
      return out;
    if (n == max_attempts) break;
    // The server's own Retry-After (seconds) on 429 and 503 replaces the
    // back-off; a single wait never exceeds ten minutes.
    double wait = backoff;
    const bool told = a.retry_after_s && (a.status == 429 || a.status == 503);
    if (told) wait = std::min(*a.retry_after_s, 600.0);
    // Retry after the wait, unless that would overrun the deadline.
    if (deadline && seconds_until(*deadline) <= wait + 0.001) {
      out.error += " (gave up after " + std::to_string(n) +
                   (n == 1 ? " attempt" : " attempts") +
                   (told ? ": the server's Retry-After of " + seconds_text(wait) +
                               " ends past the request deadline)"
                         : std::string(": no time left before the request deadline)"));
      return out;
    }
    if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    // Doubling, but a single wait never grows beyond a minute (or the
    // configured first wait, if that is longer).
    backoff = std::min(backoff * 2, std::max(policy.backoff_s, 60.0));
  }
  out.error += " (after " + std::to_string(out.attempts) +
               (out.attempts == 1 ? " attempt)" : " attempts)");
  return out;
}

std::optional<Clock::time_point> request_deadline(const nlohmann::json& request) {
  if (!request.is_object() || !request.contains("timeout_s")) return std::nullopt;
  const auto& t = request.at("timeout_s");
  if (!t.is_number()) return std::nullopt;
  const double s = std::max(0.0, t.get<double>());
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(std::min(s, 1e7)));
}

std::string shorten(const std::string& text, std::size_t n) {
  if (text.size() <= n) return text;
  return text.substr(0, n) + "...";
}

std::string server_message(const std::string& body) {
  auto j = sdk::parse_bounded_json_or_discarded(body);
  if (j.is_object() && j.contains("error")) {
    const auto& e = j.at("error");
    if (e.is_string()) return shorten(e.get<std::string>(), 500);
    if (e.is_object() && e.contains("message") && e.at("message").is_string()) {
      std::string m = e.at("message").get<std::string>();
      if (e.contains("type") && e.at("type").is_string())
        m = e.at("type").get<std::string>() + ": " + m;
      return shorten(m, 500);
    }
  }
  if (j.is_object() && j.contains("message") && j.at("message").is_string())
    return shorten(j.at("message").get<std::string>(), 500);
  return body.empty() ? "(empty body)" : shorten(body, 500);
}

std::string api_key_from_env(const sdk::Params& params, const std::string& key,
                             const std::string& fallback_name) {
  const std::string name = params.string(key, fallback_name);
  if (name.empty()) throw sdk::ParamError(params.path(key), "expected the name of an environment variable");
  const char* value = std::getenv(name.c_str());
  if (!value || !*value)
    throw sdk::ParamError(params.path(key), "environment variable " + name +
                                                " (holding the API key) is unset or empty");
  // A key goes into a header line as written: a CR or LF in it would add
  // headers of its own. The value is a secret and is never echoed.
  if (has_control_character(value))
    throw sdk::ParamError(params.path(key), "environment variable " + name +
                                                " (holding the API key) contains a control character");
  return value;
}

bool has_control_character(std::string_view text) {
  return std::any_of(text.begin(), text.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u < 0x20 || u == 0x7f;
  });
}

nlohmann::json parse_request(const std::string& request_json) {
  auto j = sdk::parse_bounded_json_or_discarded(request_json);
  if (j.is_discarded() || !j.is_object())
    throw std::invalid_argument("the LLM request is not a JSON object");
  if (!j.contains("messages") || !j.at("messages").is_array())
    throw std::invalid_argument("the LLM request has no \"messages\" list");
  return j;
}

void read_token_counts(const nlohmann::json& response, sdk::LlmBackend::Reply& reply) {
  auto count = [](const nlohmann::json& parent, const char* key) -> std::optional<std::int64_t> {
    if (!parent.is_object()) return std::nullopt;
    const auto it = parent.find(key);
    if (it == parent.end() || !it->is_number_integer() || it->get<std::int64_t>() < 0) return std::nullopt;
    return it->get<std::int64_t>();
  };
  if (!response.is_object()) return;
  const auto usage = response.find("usage");
  if (usage != response.end() && usage->is_object()) {
    reply.prompt_tokens = count(*usage, "prompt_tokens");
    if (const auto details = usage->find("prompt_tokens_details"); details != usage->end())
      reply.cached_tokens = count(*details, "cached_tokens");
  }
  if (reply.cached_tokens) return;
  const auto timings = response.find("timings");
  if (timings == response.end()) return;
  const auto evaluated = count(*timings, "prompt_n");
  const auto cached = count(*timings, "cache_n");
  if (!evaluated || !cached) return;
  reply.cached_tokens = *cached;
  if (!reply.prompt_tokens) reply.prompt_tokens = *evaluated + *cached;
}

sdk::LlmBackend::Reply exchange(const std::string& url, const std::vector<std::string>& headers,
                                const nlohmann::json& body, const HttpPolicy& policy,
                                const nlohmann::json& request, const AnswerReader& read,
                                const std::string& expected, const TokenReader& tokens) {
  // The latency a live server reports is the wall time of the whole
  // exchange, retries and their waits included. The host records it in the
  // cassette (model_latency_s) and the replay backend plays it back, so a
  // replay still logs what the recorded run logged.
  const auto t0 = Clock::now();
  const auto outcome = post_json(url, headers, body.dump(), policy, request_deadline(request));
  sdk::LlmBackend::Reply r;
  r.attempts = outcome.attempts;
  r.latency_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!outcome.ok) {
    r.error = outcome.error;
    r.reason = outcome.reason;
    // What was read of an over-size answer goes to the host's cassette.
    if (outcome.too_large) r.text = outcome.body;
    return r;
  }
  // The answer arrived: whatever the model wrote is passed on untouched.
  // Bounded: the readers serialise parts of the answer, which recurses once
  // per level, so a deeply nested one is refused here as malformed.
  nlohmann::json j(nlohmann::json::value_t::discarded);
  try {
    j = sdk::parse_bounded_json(outcome.body);
  } catch (const sdk::JsonLimitError& e) {
    r.reason = sdk::llm::kMalformedJson;
    r.error = std::string("malformed_json: the answer is ") + e.what();
    return r;
  } catch (const nlohmann::json::exception&) {
    // Not JSON: the reader says what it expected, below.
  }
  if (tokens) tokens(j, r);
  if (auto text = read(j)) {
    r.ok = true;
    r.text = std::move(*text);
    return r;
  }
  r.reason = sdk::llm::kMalformedJson;
  r.error = "malformed_json: unexpected response (" + expected + "): " + shorten(outcome.body, 300);
  return r;
}

}  // namespace arcmas::plugins::llm
