// The integrators of plants with the ABI's growth, in process: the event
// integrator's bisection, its first event_update and its count of events,
// the self-stepping integrator's grid (a shorter step to an off-grid end and
// back onto the grid), the factory's choice, and the plant's do_step error.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>

#include "base/errors.hpp"
#include "config/document.hpp"
#include "plant/event_integrator.hpp"
#include "plant/plant_integrator.hpp"
#include "plant/plant_system.hpp"
#include "plant/self_stepping_integrator.hpp"
#include "plugin/plugin_loader.hpp"
#include "test_support.hpp"

using namespace arcmas;

namespace {

struct Fixture {
  PluginLoader loader;
  Document doc;
  std::unique_ptr<PlantInstance> plant;
  std::unique_ptr<PlantSystem> system;
  Fixture(const std::string& name, const std::string& params, std::size_t n_states)
      : doc(load_yaml_text("plant:\n  params: " + params + "\n", "test.yaml")) {
    const auto& plugin = loader.load((arcmas::test::test_plugin_dir() / (name + ".so")).string(), ARCMAS_KIND_PLANT);
    plant = std::make_unique<PlantInstance>(plugin, doc, "/plant/params",
                                            nlohmann::json{{"name", name}, {"seed", 1}, {"sample_period_s", 1.0}});
    system = std::make_unique<PlantSystem>(*plant, n_states, std::vector<double>{0.0}, std::vector<const Profile*>{},
                                           false);
    system->set_commands({0.0});
    system->set_growth(plant->read_growth(plant->describe()));
  }
};

SolverConfig rk4(double step_s) {
  SolverConfig c;
  c.method = "rk4";
  c.step_s = step_s;
  return c;
}

}  // namespace

TEST_CASE("the bisection puts a bounce within its tolerance of the analytic time, for any step") {
  const double t1 = std::sqrt(2 * 10 / 9.81);
  for (const double step : {0.5, 0.1, 0.013}) {
    INFO("step " << step << " s");
    Fixture f("bouncing_ball", "{h0: 10, e: 0.8}", 2);
    REQUIRE(f.system->root_count() == 1);
    double x[2] = {10.0, 0.0};
    EventIntegrator integ(rk4(step), *f.system, 0.0, x);
    integ.advance(2.0, x);
    CHECK(integ.events() == 1);
    double y[2] = {0, 0};
    f.system->outputs(2.0, x, y);
    CHECK(y[0] == 1);
    // Located just past the impact, by no more than the tolerance (and a rounding).
    CHECK(y[1] >= t1 - 1e-12);
    CHECK(y[1] - t1 <= kBisectionTolerance_s + 1e-12);
    const double v = 0.8 * 9.81 * t1, s = 2.0 - t1;
    CHECK(x[0] == Approx(v * s - 9.81 * s * s / 2).margin(1e-8));
  }
}

TEST_CASE("the first event_update runs when the integrator is made, and the time events follow it") {
  Fixture f("staircase_plant", "{period: 0.3}", 1);
  double x[1] = {0.0};
  auto integ = make_plant_integrator(rk4(1.0), *f.system, 0.0, x);
  auto* events = dynamic_cast<EventIntegrator*>(integ.get());
  REQUIRE(events != nullptr);
  CHECK(events->events() == 0);
  integ->advance(1.0, x);
  CHECK(events->events() == 3);  // 0.3, 0.6, 0.9
  // x = (1 - 0.3) + (1 - 0.6) + (1 - 0.9), exact for a piecewise-linear x.
  CHECK(x[0] == Approx(1.2).margin(1e-12));
}

TEST_CASE("a plant without the growth gets the solver itself, not a wrapper") {
  PluginLoader loader;
  const auto& plugin = loader.load((arcmas::test::test_plugin_dir() / "lag_plant.so").string(), ARCMAS_KIND_PLANT);
  Document doc = load_yaml_text("plant:\n  params: {}\n", "test.yaml");
  PlantInstance plant(plugin, doc, "/plant/params", {{"name", "lag_plant"}, {"seed", 1}, {"sample_period_s", 1.0}});
  PlantSystem sys(plant, 1, {0.0}, {}, false);
  sys.set_growth(plant.read_growth(plant.describe()));
  double x[1] = {0.0};
  auto integ = make_plant_integrator(rk4(1.0), sys, 0.0, x);
  CHECK(dynamic_cast<EventIntegrator*>(integ.get()) == nullptr);
  CHECK(dynamic_cast<SelfSteppingIntegrator*>(integ.get()) == nullptr);
}

TEST_CASE("a self-stepping plant steps on the grid of its communication step, shorter only to an off-grid end") {
  Fixture f("stepping_plant", "{tau: 5, y0: 2}", 1);
  f.system->set_commands({6.0});
  double x[1] = {2.0};
  SelfSteppingIntegrator integ(*f.system, 250'000, 0.0);  // 0.25 s
  integ.advance(0.6, x);  // 0.25, 0.5, then 0.1 to an off-grid 0.6
  CHECK(integ.stats().steps == 3);
  integ.advance(1.0, x);  // 0.15 back onto the grid, then 0.25
  CHECK(integ.stats().steps == 5);
  CHECK(x[0] == Approx(6 - 4 * std::exp(-1.0 / 5)).epsilon(1e-12));
  double y[1] = {0};
  f.system->outputs(1.0, x, y);
  CHECK(y[0] == 5);
  // A warm-up's negative times lie on the same grid.
  SelfSteppingIntegrator warm(*f.system, 250'000, -0.6);
  warm.advance(0.0, x);  // -0.6 -> -0.5 -> -0.25 -> 0
  CHECK(warm.stats().steps == 3);
}

TEST_CASE("a failing step names the plant, do_step, the time span and the plant's reason") {
  Fixture f("stepping_plant", "{fail_at: 0.5}", 1);
  double x[1] = {0.0};
  SelfSteppingIntegrator integ(*f.system, 250'000, 0.0);
  REQUIRE_THROWS_WITH(integ.advance(1.0, x),
                      "plant 'stepping_plant' do_step() from t = 0.5 s over 0.25 s failed: the model refused the "
                      "step (a test of a failing step)");
}
