#include "endpoint_pool.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <set>
#include <sstream>
#include <tuple>

#include "llm_http.hpp"

namespace arcmas::plugins::llm {

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kMaxInFlight = 4096;
constexpr double kMaxQueueWaitS = 3600;
constexpr double kMaxDownS = 3600;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string checked_url(const sdk::Params& params, const std::string& key, const nlohmann::json& value) {
  if (!value.is_string()) throw sdk::ParamError(params.path(key), "expected an http:// or https:// URL");
  std::string url = value.get<std::string>();
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0)
    throw sdk::ParamError(params.path(key), "expected an http:// or https:// URL, got '" + url + "'");
  // The broker's protocol separates URLs by spaces; a URL never holds one.
  if (std::any_of(url.begin(), url.end(), [](char c) { return static_cast<unsigned char>(c) <= 0x20 || c == 0x7f; }))
    throw sdk::ParamError(params.path(key), "the URL contains a space or a control character");
  while (!url.empty() && url.back() == '/') url.pop_back();
  return url;
}

unsigned read_limit(const sdk::Params& params, const std::string& key, unsigned fallback) {
  if (!params.has(key)) return fallback;
  return static_cast<unsigned>(params.integer(key, 0, 1, static_cast<std::int64_t>(kMaxInFlight)));
}

}  // namespace

std::vector<PoolEndpoint> read_endpoints(const sdk::Params& params, const std::string& fallback) {
  const unsigned shared_limit = read_limit(params, "max_in_flight", 0);
  std::vector<PoolEndpoint> out;
  std::set<std::string> seen;
  auto add = [&](const sdk::Params& where, const std::string& key, std::string url, unsigned limit) {
    if (!seen.insert(url).second)
      throw sdk::ParamError(where.path(key), "endpoint '" + url + "' is named twice");
    out.push_back({std::move(url), limit});
  };
  if (params.has("endpoints")) {
    if (params.has("base_url"))
      throw sdk::ParamError(params.path("endpoints"), "give either base_url or endpoints, not both");
    const auto list = params.list("endpoints");
    if (list.empty()) throw sdk::ParamError(params.path("endpoints"), "expected at least one endpoint");
    for (const auto& e : list) {
      if (!e.raw().is_object())
        throw sdk::ParamError(e.path("base_url").substr(0, e.path("base_url").rfind('.')),
                              "expected {base_url: <URL>, max_in_flight: <n>}");
      for (const auto& [k, v] : e.raw().items())
        if (k != "base_url" && k != "max_in_flight")
          throw sdk::ParamError(e.path(k), "unknown key '" + k + "'; expected base_url or max_in_flight");
      if (!e.has("base_url")) throw sdk::ParamError(e.path("base_url"), "missing required parameter");
      add(e, "base_url", checked_url(e, "base_url", e.raw().at("base_url")), read_limit(e, "max_in_flight", shared_limit));
    }
    return out;
  }
  if (!params.has("base_url")) {
    add(params, "base_url", fallback, shared_limit);
    return out;
  }
  const nlohmann::json& b = params.raw().at("base_url");
  if (b.is_array()) {
    if (b.empty()) throw sdk::ParamError(params.path("base_url"), "expected at least one URL");
    for (std::size_t i = 0; i < b.size(); ++i) {
      const std::string key = "base_url." + std::to_string(i);
      add(params, key, checked_url(params, key, b[i]), shared_limit);
    }
    return out;
  }
  add(params, "base_url", checked_url(params, "base_url", b), shared_limit);
  return out;
}

PoolPolicy read_pool_policy(const sdk::Params& params) {
  PoolPolicy p;
  p.max_queue_wait_s = params.positive("max_queue_wait_s", p.max_queue_wait_s);
  if (p.max_queue_wait_s > kMaxQueueWaitS)
    throw sdk::ParamError(params.path("max_queue_wait_s"), "must be at most 3600 s");
  p.endpoint_down_s = params.number("endpoint_down_s", p.endpoint_down_s);
  if (!(p.endpoint_down_s >= 0) || p.endpoint_down_s > kMaxDownS)
    throw sdk::ParamError(params.path("endpoint_down_s"), "expected a number of seconds between 0 and 3600");
  return p;
}

EndpointPool::EndpointPool(std::vector<PoolEndpoint> endpoints, PoolPolicy policy, std::string broker_socket)
    : endpoints_(std::move(endpoints)),
      policy_(policy),
      broker_socket_(std::move(broker_socket)),
      in_flight_(endpoints_.size(), 0),
      granted_(endpoints_.size(), 0),
      down_until_(endpoints_.size()) {
  counts_.answered.assign(endpoints_.size(), 0);
}

EndpointPool::~EndpointPool() = default;

EndpointPool::Lease::Lease(Lease&& other) noexcept { *this = std::move(other); }

EndpointPool::Lease& EndpointPool::Lease::operator=(Lease&& other) noexcept {
  if (this != &other) {
    release();
    pool_ = std::exchange(other.pool_, nullptr);
    index_ = other.index_;
    fd_ = std::exchange(other.fd_, -1);
    waited_s_ = other.waited_s_;
  }
  return *this;
}

EndpointPool::Lease::~Lease() { release(); }

void EndpointPool::Lease::release() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);  // the broker frees the slot when the connection closes
    fd_ = -1;
  } else if (pool_) {
    std::lock_guard<std::mutex> lock(pool_->mutex_);
    --pool_->in_flight_[index_];
    pool_->freed_.notify_all();
  }
  pool_ = nullptr;
}

std::vector<std::size_t> EndpointPool::candidates(const std::vector<bool>& tried) const {
  const auto now = Clock::now();
  std::vector<std::size_t> up, down;
  for (std::size_t i = 0; i < endpoints_.size(); ++i) {
    if (i < tried.size() && tried[i]) continue;
    (down_until_[i] > now ? down : up).push_back(i);
  }
  // When every endpoint left is down, one of them is tried all the same.
  return up.empty() ? down : up;
}

std::optional<EndpointPool::Lease> EndpointPool::acquire(const std::vector<bool>& tried, std::string& why) {
  std::vector<std::size_t> order;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    order = candidates(tried);
  }
  if (order.empty()) {
    why = "every endpoint failed";
    return std::nullopt;
  }
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(policy_.max_queue_wait_s));
  if (!broker_socket_.empty())
    if (auto lease = acquire_shared(order, until, why)) return lease;
  if (!why.empty()) return std::nullopt;  // the broker answered no slot in time
  return acquire_local(order, until, why);
}

void EndpointPool::count_grant(double waited_s, bool queued) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.requests;
  if (!queued) return;
  ++counts_.queued;
  counts_.wait_s += waited_s;
  counts_.longest_wait_s = std::max(counts_.longest_wait_s, waited_s);
}

std::optional<EndpointPool::Lease> EndpointPool::acquire_local(const std::vector<std::size_t>& order,
                                                               Clock::time_point until, std::string& why) {
  const auto t0 = Clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  bool queued = false;
  while (true) {
    std::optional<std::size_t> best;
    auto load = [&](std::size_t e) {
      return endpoints_[e].max_in_flight == 0 ? 0.0 : static_cast<double>(in_flight_[e]) / endpoints_[e].max_in_flight;
    };
    for (std::size_t e : order) {
      if (endpoints_[e].max_in_flight > 0 && in_flight_[e] >= endpoints_[e].max_in_flight) continue;
      // Equally loaded, the one that has had fewer: an idle pool takes turns.
      if (!best || std::tuple{load(e), in_flight_[e], granted_[e]} <
                       std::tuple{load(*best), in_flight_[*best], granted_[*best]})
        best = e;
    }
    if (best) {
      ++in_flight_[*best];
      ++granted_[*best];
      Lease l;
      l.pool_ = this;
      l.index_ = *best;
      l.waited_s_ = seconds_since(t0);
      lock.unlock();
      count_grant(l.waited_s_, queued);
      return l;
    }
    queued = true;
    if (freed_.wait_until(lock, until) == std::cv_status::timeout && Clock::now() >= until) {
      ++counts_.gave_up;
      why = "no slot of " + std::to_string(order.size()) + (order.size() == 1 ? " endpoint" : " endpoints") +
            " came free within max_queue_wait_s";
      return std::nullopt;
    }
  }
}

std::optional<EndpointPool::Lease> EndpointPool::acquire_shared(const std::vector<std::size_t>& order,
                                                                Clock::time_point until, std::string& why) {
  const auto t0 = Clock::now();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (broker_socket_.size() >= sizeof addr.sun_path) return std::nullopt;
  std::memcpy(addr.sun_path, broker_socket_.c_str(), broker_socket_.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::nullopt;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return std::nullopt;  // no broker (it ended with its sweep?): this instance's own budget
  }
  std::string line = "acquire";
  for (std::size_t e : order) line += " " + std::to_string(endpoints_[e].max_in_flight) + " " + endpoints_[e].base_url;
  line += "\n";
  if (::send(fd, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size())) {
    ::close(fd);
    return std::nullopt;
  }
  std::string answer;
  while (answer.find('\n') == std::string::npos) {
    const double left_ms = std::chrono::duration<double, std::milli>(until - Clock::now()).count();
    if (left_ms <= 0) {
      ::close(fd);  // gives up the place in the queue
      std::lock_guard<std::mutex> lock(mutex_);
      ++counts_.gave_up;
      why = "no slot of " + std::to_string(order.size()) + (order.size() == 1 ? " endpoint" : " endpoints") +
            " came free within max_queue_wait_s (the campaign's budget)";
      return std::nullopt;
    }
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min(std::ceil(left_ms), 1e9)));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;
    char buf[256];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) {
      ::close(fd);
      return std::nullopt;  // the broker went away
    }
    answer.append(buf, static_cast<std::size_t>(n));
  }
  std::istringstream in(answer);
  std::string word;
  std::size_t index = 0;
  int queued = 0;
  if (!(in >> word >> index >> queued) || word != "grant" || index >= order.size()) {
    ::close(fd);
    return std::nullopt;
  }
  Lease l;
  l.pool_ = this;
  l.index_ = order[index];
  l.fd_ = fd;
  l.waited_s_ = seconds_since(t0);
  count_grant(l.waited_s_, queued != 0);
  return l;
}

void EndpointPool::mark_down(std::size_t i) {
  std::lock_guard<std::mutex> lock(mutex_);
  down_until_[i] = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(policy_.endpoint_down_s));
}

void EndpointPool::count_answer(std::size_t i) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.answered[i];
}

void EndpointPool::count_failover() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.failovers;
}

PoolCounts EndpointPool::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

std::unique_ptr<EndpointPool> open_endpoint_pool(const sdk::Params& params, const std::string& fallback) {
  auto endpoints = read_endpoints(params, fallback);
  const PoolPolicy policy = read_pool_policy(params);
  const char* broker = std::getenv(kBrokerVariable);
  return std::make_unique<EndpointPool>(std::move(endpoints), policy, broker ? broker : "");
}

}  // namespace arcmas::plugins::llm
