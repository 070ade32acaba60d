// SIGINT and SIGTERM while one run is running: they ask it to stop at the
// next event, and the handlers in force before are restored afterwards.
#pragma once

#include <atomic>
#include <csignal>

namespace arcmas {

/** Installs the stop handlers for its lifetime; one at a time per process. */
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /** Set once a signal arrived; the simulation polls it between events. */
  const std::atomic<bool>* flag() const;
  bool stopped() const { return flag()->load(); }

 private:
  using Handler = void (*)(int);
  Handler old_int_;
  Handler old_term_;
};

}  // namespace arcmas
