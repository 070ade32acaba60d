// SIGINT and SIGTERM while one run is running: they ask it to stop at the
// next event, and the handlers in force before are restored afterwards,
// with their flags and masks (a hosting interpreter's, such as Python's,
// come back as they were).
#pragma once

#include <signal.h>

#include <atomic>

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
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

}  // namespace arcmas
