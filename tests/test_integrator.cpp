#include <catch2/catch.hpp>

#include <cmath>

#include "base/errors.hpp"
#include "plant/integrator.hpp"

using namespace arcmas;

namespace {

// dx/dt = -x / tau, exact solution x0 * exp(-t / tau); the Jacobian -1/tau.
class Decay final : public OdeSystem {
 public:
  explicit Decay(double tau) : tau_(tau) {}
  std::size_t size() const override { return 1; }
  void rhs(double, const double* x, double* dx) override { dx[0] = -x[0] / tau_; }
  bool has_jacobian() const override { return true; }
  void jacobian(double, const double*, double* j) override { j[0] = -1.0 / tau_; }

 private:
  double tau_;
};

class Throws final : public OdeSystem {
 public:
  std::size_t size() const override { return 1; }
  void rhs(double t, const double*, double* dx) override {
    if (t > 1.0) throw std::runtime_error("the plant broke");
    dx[0] = 1.0;
  }
};

// dx/dt = u, u held by the caller: any Runge-Kutta method is exact for it
// while u is constant, so an error can only come from an old u kept.
class Ramp final : public OdeSystem {
 public:
  std::size_t size() const override { return 1; }
  void rhs(double, const double*, double* dx) override { dx[0] = u; }
  double u{1.0};
};

}  // namespace

TEST_CASE("the fixed-step methods take the configured step and cross short segments in equal steps") {
  for (const char* method : {"rk4", "arkode_erk_fixed"}) {
    INFO(method);
    Decay sys(300.0);
    SolverConfig c;
    c.method = method;
    c.step_s = 0.5;
    double x[1] = {1000.0};
    auto integ = Integrator::create(c, sys, 0.0, x);
    for (int k = 1; k <= 500; ++k) integ->advance(2.0 * k, x);
    // Order 4 at h/tau = 1/600: the error is far below 1e-9 relative.
    CHECK(x[0] == Approx(1000.0 * std::exp(-1000.0 / 300.0)).epsilon(1e-9));
    CHECK(integ->stats().steps == 2000);
    integ->advance(1000.3, x);  // 0.3 s: one shorter step
    CHECK(integ->stats().steps == 2001);
    if (std::string(method) == "rk4") CHECK(integ->stats().rhs_evals == 4 * 2001);
  }
}

TEST_CASE("a fixed-step method restarted at an input change uses the new input only") {
  for (const char* method : {"rk4", "arkode_erk_fixed"}) {
    INFO(method);
    Ramp sys;
    SolverConfig c;
    c.method = method;
    c.step_s = 2.0;
    double x[1] = {0.0};
    auto integ = Integrator::create(c, sys, 0.0, x);
    for (int k = 1; k <= 5; ++k) integ->advance(2.0 * k, x);
    CHECK(x[0] == Approx(10.0).margin(1e-12));
    sys.u = -3.0;
    integ->reinit(10.0, x);
    for (int k = 6; k <= 10; ++k) integ->advance(2.0 * k, x);
    CHECK(x[0] == Approx(10.0 - 30.0).margin(1e-12));
  }
}

TEST_CASE("both solvers integrate to the stop time with the asked accuracy") {
  for (const char* method : {"arkode_erk", "cvode_bdf"}) {
    INFO(method);
    Decay sys(300.0);
    SolverConfig c;
    c.method = method;
    c.rtol = 1e-7;
    c.atol = 1e-10;
    c.max_step_s = 2.0;
    double x[1] = {1000.0};
    auto integ = Integrator::create(c, sys, 0.0, x);
    for (int k = 1; k <= 500; ++k) {
      integ->advance(2.0 * k, x);
      if (k % 50 == 0) integ->reinit(2.0 * k, x);  // a discontinuity that changes nothing
    }
    CHECK(x[0] == Approx(1000.0 * std::exp(-1000.0 / 300.0)).epsilon(1e-5));
    const auto s = integ->stats();
    CHECK(s.rhs_evals > 0);
    CHECK(s.steps >= 500);  // at most 2 s per step, counted across re-inits
    if (std::string(method) == "cvode_bdf") CHECK(s.jac_evals > 0);
  }
}

TEST_CASE("a failure names the SUNDIALS call, the time and the cause") {
  Throws sys;
  SolverConfig c;
  c.method = "arkode_erk";
  c.rtol = 1e-7;
  c.atol = 1e-10;
  c.max_step_s = 0.5;
  double x[1] = {0.0};
  auto integ = Integrator::create(c, sys, 0.0, x);
  integ->advance(1.0, x);
  REQUIRE_THROWS_WITH(integ->advance(3.0, x), Catch::Contains("ERKStepEvolve") && Catch::Contains("t = 3") &&
                                                  Catch::Contains("the plant broke"));
}

TEST_CASE("an unknown method is refused") {
  Decay sys(1.0);
  SolverConfig c;
  c.method = "euler";
  double x[1] = {1.0};
  REQUIRE_THROWS_AS(Integrator::create(c, sys, 0.0, x), ConfigError);
}
