// The first-order-plus-dead-time fit (design/fopdt_fit) on responses whose
// model is known, and its refusals.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>

#include "design/fopdt_fit.hpp"

using namespace arcmas::design;

namespace {

StepResponse sampled(double duration, double dt, double y0, double du, auto&& y_of_t) {
  StepResponse r;
  r.y0 = y0;
  r.du = du;
  for (double t = 0; t <= duration + 1e-9; t += dt) {
    r.t.push_back(t);
    r.y.push_back(y_of_t(t));
  }
  return r;
}

}  // namespace

TEST_CASE("an exact first-order-plus-dead-time response is fitted back to its model", "[design]") {
  const Fopdt truth{-0.119, 334.0, 37.0};
  const auto r = sampled(4000, 2, 18.0, 5.0, [&](double t) { return fopdt_response(truth, 18.0, 5.0, t); });
  const FopdtFit f = fit_fopdt(r);
  CHECK(f.model.Kp == Approx(truth.Kp).epsilon(1e-6));
  CHECK(f.model.tau == Approx(truth.tau).epsilon(1e-4));
  CHECK(f.model.theta == Approx(truth.theta).epsilon(1e-3));
  CHECK(f.residual < 1e-5);
  // The two-point start is close already; the least squares only polishes it.
  CHECK(f.two_point.tau == Approx(truth.tau).epsilon(0.02));
}

TEST_CASE("a first-order response behind a lag is fitted with the lag as part of its delay", "[design]") {
  // tau 334 s behind a 20 s first-order lag: the exact response of the pair.
  const double tau = 334, lag = 20;
  const auto r = sampled(4000, 2, 0.0, 1.0, [&](double t) {
    return 1.0 - (tau * std::exp(-t / tau) - lag * std::exp(-t / lag)) / (tau - lag);
  });
  const FopdtFit f = fit_fopdt(r);
  INFO("Kp " << f.model.Kp << ", tau " << f.model.tau << " s, theta " << f.model.theta << " s, residual " << f.residual);
  // The model cannot be exact here: Kp moves a little to fit the start.
  CHECK(f.model.Kp == Approx(1.0).epsilon(1e-3));
  // Skogestad's half rule would give tau + lag/2 = 344 s and theta = 10 s;
  // the least squares fit here gives about 336 s and 19 s (the lag is
  // nearly all delay), and the sum tau + theta stays at 354 s.
  CHECK(f.model.tau + f.model.theta == Approx(tau + lag).epsilon(0.01));
  CHECK(f.model.theta > 0.0);
  CHECK(f.model.theta < lag);
  CHECK(f.residual < 0.01);
}

TEST_CASE("the fit refuses a response that gives no trustworthy model", "[design]") {
  const Fopdt m{2.0, 300.0, 0.0};
  // Too short: stopped at one time constant.
  const auto short_window = sampled(300, 2, 0, 1, [&](double t) { return fopdt_response(m, 0, 1, t); });
  CHECK_THROWS_WITH(fit_fopdt(short_window), Catch::Matchers::Contains("has not settled"));
  // The MV does not move the CV.
  const auto flat = sampled(3000, 2, 5, 1, [](double) { return 5.0; });
  CHECK_THROWS_WITH(fit_fopdt(flat), Catch::Matchers::Contains("does not move it"));
  StepResponse zero = sampled(3000, 2, 0, 0, [&](double t) { return fopdt_response(m, 0, 1, t); });
  CHECK_THROWS_AS(fit_fopdt(zero), std::invalid_argument);
  StepResponse few;
  few.t = {0, 1, 2};
  few.y = {0, 1, 2};
  few.du = 1;
  CHECK_THROWS_AS(fit_fopdt(few), std::invalid_argument);
}
