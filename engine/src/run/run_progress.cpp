#include "run/run_progress.hpp"

#include <chrono>
#include <string>

#include <spdlog/logger.h>

#include "output/log.hpp"
#include "run/clock_text.hpp"

namespace arcmas {

ProgressFn run_progress(SimTime warmup) {
  if (!host_logger().should_log(spdlog::level::info)) return {};
  return [warmup, started = std::chrono::steady_clock::now()](SimTime t, SimTime end) {
    // The ETA is for the whole run, warm-up included, at the rate so far.
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const std::string eta = eta_text(elapsed, static_cast<double>(t + warmup) / static_cast<double>(end + warmup));
    // The warm-up runs from -warmup to 0: its own count, not a negative time.
    if (t < 0) {
      host_logger().info("warm-up: simulated {:.2f} h of {:.2f} h ({:.0f} %), {}", to_seconds(t + warmup) / 3600,
                         to_seconds(warmup) / 3600,
                         100.0 * static_cast<double>(t + warmup) / static_cast<double>(warmup), eta);
      return;
    }
    host_logger().info("simulated {:.2f} h of {:.2f} h ({:.0f} %), {}", to_seconds(t) / 3600, to_seconds(end) / 3600,
                       100.0 * static_cast<double>(t) / static_cast<double>(end), eta);
  };
}

}  // namespace arcmas
