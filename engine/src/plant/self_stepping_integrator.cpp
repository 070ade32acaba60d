#include "plant/self_stepping_integrator.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

SelfSteppingIntegrator::SelfSteppingIntegrator(PlantSystem& system, SimTime communication_step, double t0)
    : system_(system), h_(communication_step), t_(seconds_to_simtime(t0)) {
  if (h_ <= 0) throw RunError(fmt::format("a communication step must be > 0, got {} s", to_seconds(h_)));
}

void SelfSteppingIntegrator::advance(double t_out, double* x) {
  const SimTime end = seconds_to_simtime(t_out);
  while (t_ < end) {
    // The next point of the grid k * h_ after t_ (floor division also for a
    // warm-up's negative times).
    SimTime k = t_ / h_;
    if (k * h_ > t_) --k;
    const SimTime next = std::min(end, (k + 1) * h_);
    system_.do_step(to_seconds(t_), to_seconds(next - t_), x);
    ++steps_;
    t_ = next;
  }
}

}  // namespace arcmas
