// The augmented system the integrator sees: plant states plus actuator lags,
// with the analytic Jacobian extended through the lags by the chain rule,
// and the solver using that Jacobian only when the plant's vtable has one.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "base/errors.hpp"
#include "config/document.hpp"
#include "plant/integrator.hpp"
#include "plant/plant_system.hpp"
#include "plugin/plugin_loader.hpp"
#include "test_support.hpp"

using namespace arcmas;

namespace {

// Passes everything through and counts the Jacobians the solver asks for.
class CountingSystem final : public OdeSystem {
 public:
  explicit CountingSystem(PlantSystem& system) : system_(system) {}
  std::size_t size() const override { return system_.size(); }
  void rhs(double t, const double* x, double* dxdt) override { system_.rhs(t, x, dxdt); }
  bool has_jacobian() const override { return system_.has_jacobian(); }
  void jacobian(double t, const double* x, double* jac) override {
    ++jacobians;
    system_.jacobian(t, x, jac);
  }
  long jacobians{0};

 private:
  PlantSystem& system_;
};

}  // namespace

TEST_CASE("the augmented Jacobian matches central differences of the right-hand side") {
  PluginLoader loader;
  const auto& plugin = loader.load("cowbarn", ARCMAS_KIND_PLANT);
  Document doc = load_yaml_text("plant:\n  params: {P_h: 50000, UA: 2000, Q_min: 0.1}\n", "test.yaml");
  const nlohmann::json context = {{"name", "cowbarn"}, {"seed", 1}, {"sample_period_s", 2.0}};
  PlantInstance plant(plugin, doc, "/plant/params", context);
  auto t_out = Profile::parse(nlohmann::json::parse(R"({"knots": [[0, 0], [1000, -10]]})"), "/T_out");
  auto cows = Profile::parse(80, "/n_cows");
  auto q = Profile::parse(0.001, "/q");
  auto ua = Profile::parse(300, "/ua");
  // u1 lagged (20 s), u2 without a lag.
  PlantSystem sys(plant, 2, {20.0, 0.0}, {t_out.get(), cows.get(), q.get(), ua.get()}, true);
  sys.set_commands({70.0, 35.0});
  REQUIRE(sys.size() == 3);
  REQUIRE(sys.lag_index(0) == 2);
  REQUIRE(sys.lag_index(1) == -1);

  const double t = 400.0;
  std::vector<double> x = {1500.0, 3.0, 40.0};
  std::vector<double> jac(9);
  sys.jacobian(t, x.data(), jac.data());
  for (std::size_t j = 0; j < 3; ++j) {
    const double h = 1e-5 * std::max(1.0, std::fabs(x[j]));
    auto xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    std::vector<double> fp(3), fm(3);
    sys.rhs(t, xp.data(), fp.data());
    sys.rhs(t, xm.data(), fm.data());
    for (std::size_t i = 0; i < 3; ++i) {
      INFO("d f" << i << " / d x" << j);
      CHECK(jac[i * 3 + j] == Approx((fp[i] - fm[i]) / (2 * h)).margin(1e-10));
    }
  }
  // The lag row: d(u1_act)/dt = (u1 - u1_act) / 20.
  std::vector<double> f(3);
  sys.rhs(t, x.data(), f.data());
  CHECK(f[2] == Approx((70.0 - 40.0) / 20.0));
  // The continuous disturbance is evaluated at t (T_out = -4 at 400 s).
  std::vector<double> d;
  sys.disturbances_at(t, d);
  CHECK(d[0] == Approx(-4.0));
}

TEST_CASE("cvode_bdf uses the plant's Jacobian if its vtable has one, finite differences if not") {
  for (const std::string name : {"lag_plant", "lag_plant_fd"}) {
    INFO(name);
    const bool analytic = name == "lag_plant";
    PluginLoader loader;
    const auto so = arcmas::test::test_plugin_dir() / (name + ".so");
    const auto& plugin = loader.load(so.string(), ARCMAS_KIND_PLANT);
    Document doc = load_yaml_text("plant:\n  params: {}\n", "test.yaml");
    const nlohmann::json context = {{"name", name}, {"seed", 1}, {"sample_period_s", 2.0}};
    PlantInstance plant(plugin, doc, "/plant/params", context);
    REQUIRE(plant.has_jacobian() == analytic);
    CHECK(plant.describe().contains("jacobian") == false);

    PlantSystem sys(plant, 1, {0.0}, {}, plant.has_jacobian());
    sys.set_commands({50.0});
    CountingSystem counted(sys);
    SolverConfig config;
    config.method = "cvode_bdf";
    config.rtol = 1e-7;
    config.atol = 1e-10;
    config.max_step_s = 10.0;
    double x[1] = {0.0};
    auto solver = Integrator::create(config, counted, 0.0, x);
    solver->advance(300.0, x);
    // x = 50 (1 - exp(-t / 100)) either way.
    CHECK(x[0] == Approx(50.0 * (1.0 - std::exp(-3.0))).epsilon(1e-5));
    if (analytic) {
      CHECK(counted.jacobians > 0);
    } else {
      CHECK(counted.jacobians == 0);
      const double u = 50.0;
      double jac[2];
      CHECK_THROWS_AS(plant.jacobian(0.0, x, &u, nullptr, jac), RunError);
      CHECK_THROWS_WITH(plant.jacobian(0.0, x, &u, nullptr, jac),
                        "plugin 'lag_plant_fd' has no analytic Jacobian");
    }
  }
}
