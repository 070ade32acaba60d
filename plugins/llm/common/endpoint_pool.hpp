/**
 * @file endpoint_pool.hpp
 * @brief The endpoints of an HTTP backend (one base URL, or a pool of
 *        them) and the budget of requests each may have in flight.
 *
 * Before a request is sent it takes a slot of one endpoint: the least
 * loaded of those not marked down with a slot free. Inside a `sweep` or
 * `compare` the runner's request broker hands the slots out, so that the
 * budget is shared by every run of the campaign on this machine (the
 * socket is named by ARCMAS_REQUEST_BROKER); outside one, or when the
 * broker cannot be reached, the backend instance counts its own. A wait
 * for a slot is bounded by max_queue_wait_s and is not counted against the
 * request's deadline.
 */
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/params.hpp"

namespace arcmas::plugins::llm {

/** One server of a backend. */
struct PoolEndpoint {
  std::string base_url;    ///< without trailing slashes
  unsigned max_in_flight;  ///< requests in flight at once; 0: no cap
};

/** The pool's own bounds. */
struct PoolPolicy {
  double max_queue_wait_s{300.0};  ///< longest wait for a free slot before the call fails
  double endpoint_down_s{30.0};    ///< how long an endpoint that failed is passed over
};

/** Read the endpoints (base_url as a string or a list, or endpoints:
 *  [{base_url, max_in_flight}]), max_in_flight, max_queue_wait_s and
 *  endpoint_down_s from @p params; ParamError, on the key at fault, for a
 *  pool that is not one. @p fallback: the base URL when none is given. */
std::vector<PoolEndpoint> read_endpoints(const sdk::Params& params, const std::string& fallback);
PoolPolicy read_pool_policy(const sdk::Params& params);

/** What a pool has seen, for the run's log. */
struct PoolCounts {
  std::uint64_t requests{0};  ///< slots taken
  std::uint64_t queued{0};    ///< of them, those that waited for a slot
  double wait_s{0};           ///< their summed waits
  double longest_wait_s{0};
  std::uint64_t gave_up{0};   ///< waits that reached max_queue_wait_s
  std::uint64_t failovers{0}; ///< requests sent again to another endpoint after one failed
  std::vector<std::uint64_t> answered;  ///< per endpoint: exchanges that ended with an answer
};

class EndpointPool {
 public:
  /** @p broker_socket: the broker's socket ("" for none: this instance
   *  keeps its own budget). */
  EndpointPool(std::vector<PoolEndpoint> endpoints, PoolPolicy policy, std::string broker_socket);
  ~EndpointPool();
  EndpointPool(const EndpointPool&) = delete;
  EndpointPool& operator=(const EndpointPool&) = delete;

  /** A slot held on one endpoint until the lease is destroyed. */
  class Lease {
   public:
    Lease() = default;
    Lease(Lease&& other) noexcept;
    Lease& operator=(Lease&& other) noexcept;
    ~Lease();
    std::size_t index() const { return index_; }
    double waited_s() const { return waited_s_; }

   private:
    friend class EndpointPool;
    EndpointPool* pool_{nullptr};
    std::size_t index_{0};
    int fd_{-1};  // the broker connection that holds the slot, if any
    double waited_s_{0};
    void release() noexcept;
  };

  /** Wait (at most max_queue_wait_s) for a slot on an endpoint not in
   *  @p tried, preferring those not marked down; nullopt with @p why when
   *  none came in time or every endpoint was tried. */
  std::optional<Lease> acquire(const std::vector<bool>& tried, std::string& why);

  /** The endpoint @p i failed: passed over for endpoint_down_s. */
  void mark_down(std::size_t i);
  void count_answer(std::size_t i);
  void count_failover();

  const std::vector<PoolEndpoint>& endpoints() const { return endpoints_; }
  std::size_t size() const { return endpoints_.size(); }
  bool shared() const { return !broker_socket_.empty(); }
  PoolCounts counts() const;

 private:
  using Clock = std::chrono::steady_clock;
  std::vector<std::size_t> candidates(const std::vector<bool>& tried) const;
  std::optional<Lease> acquire_local(const std::vector<std::size_t>& order, Clock::time_point until, std::string& why);
  std::optional<Lease> acquire_shared(const std::vector<std::size_t>& order, Clock::time_point until, std::string& why);
  void count_grant(double waited_s, bool queued);

  std::vector<PoolEndpoint> endpoints_;
  PoolPolicy policy_;
  std::string broker_socket_;
  mutable std::mutex mutex_;
  std::condition_variable freed_;
  std::vector<unsigned> in_flight_;       // this instance's own budget (no broker)
  std::vector<std::uint64_t> granted_;  // slots it handed out, per endpoint
  std::vector<Clock::time_point> down_until_;
  PoolCounts counts_;
};

/** Where a sweep's or compare's request broker listens, set for its workers. */
inline constexpr const char* kBrokerVariable = "ARCMAS_REQUEST_BROKER";

/** The pool @p params describe (read_endpoints, read_pool_policy), taking
 *  its slots from the broker that kBrokerVariable names, if it is set. */
std::unique_ptr<EndpointPool> open_endpoint_pool(const sdk::Params& params, const std::string& fallback);

}  // namespace arcmas::plugins::llm
