// The fmu plant at the plugin's level: the test FMUs the build makes from
// test_fmus/, driven through the plant class and through the vtable the
// entry point returns, as the host would drive them.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "fmu_archive.hpp"
#include "fmu_plant.hpp"

using arcmas::plugins::FmuPlant;
using nlohmann::json;
namespace sdk = arcmas::sdk;
namespace fs = std::filesystem;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

std::string fmu_file(const std::string& name) { return std::string(ARCMAS_TEST_FMU_DIR) + "/" + name + ".fmu"; }

sdk::Host& no_host() {
  static sdk::Host host(nullptr);
  return host;
}

std::unique_ptr<FmuPlant> make(const std::string& name, json params = json::object()) {
  params["fmu"] = fmu_file(name);
  return std::make_unique<FmuPlant>(sdk::Params(params), sdk::Context(json{{"name", "plant"}}), no_host());
}

/** The key and message of the ParamError that creating the plant raises. */
std::pair<std::string, std::string> refusal(const std::string& name, json params = json::object()) {
  try {
    make(name, std::move(params));
  } catch (const sdk::ParamError& e) {
    return {e.key(), e.what()};
  }
  return {"", "no error"};
}

const std::array<double, 4> kNominal{5.0, 80.0, 0.0, 0.0};  // T_out, n_cows, q_co2_extra, UA_extra
const json kBarnDisturbances = json::array({"T_out", "n_cows", "q_co2_extra", "UA_extra"});

// What a host records of the plugin's calls back.
struct Recorder {
  std::vector<std::pair<std::string, std::string>> param_errors;
  std::vector<std::string> logs;
  arcmas_host host{};
  Recorder() {
    host.struct_size = sizeof(arcmas_host);
    host.ctx = this;
    host.log = [](void* ctx, int32_t, const char* m) { static_cast<Recorder*>(ctx)->logs.emplace_back(m); };
    host.param_error = [](void* ctx, const char* key, const char* m) {
      static_cast<Recorder*>(ctx)->param_errors.emplace_back(key, m);
    };
  }
};

const arcmas_plant_vtable& plant_vtable() {
  return *static_cast<const arcmas_plant_vtable*>(arcmas_plugin_entry()->vtable);
}

}  // namespace

TEST_CASE("fmu: the barn as an FMI 2.0 model exchange FMU describes itself from its model description") {
  auto barn = make("barn_me2", {{"disturbances", {"T_out", "n_cows", "q_co2_extra", "UA_extra"}}});
  const auto d = barn->describe();
  REQUIRE(d["states"].size() == 2);
  CHECK(d["states"][0]["name"] == "C");
  CHECK(d["states"][0]["unit"] == "ppm");  // from its declared type
  CHECK(d["states"][0]["min"] == 0.0);
  CHECK(d["states"][1]["unit"] == "degC");
  CHECK(d["states"][1]["guess"] == 5.0);
  REQUIRE(d["inputs"].size() == 2);
  CHECK(d["inputs"][0] == json{{"name", "u1"}, {"unit", "%"}, {"min", 0.0}, {"max", 100.0}, {"nominal", 50.0}});
  CHECK(d["inputs"][1]["name"] == "u2");
  REQUIRE(d["disturbances"].size() == 4);
  CHECK(d["disturbances"][0] == json{{"name", "T_out"}, {"unit", "degC"}, {"nominal", 5.0}});
  CHECK(d["disturbances"][1]["nominal"] == 80.0);
  CHECK_FALSE(d.contains("stepping"));
  CHECK_FALSE(d.contains("event_indicators"));
  const auto& f = d["fmu"];
  CHECK(f["fmi_version"] == "2.0");
  CHECK(f["model_name"] == "barn");
  CHECK(f["instantiation_token"] == "{arcmas-test-barn_me2}");
  CHECK(f["generation_tool"] == "arcmas test sources");
  CHECK(f["interface"] == "model_exchange");
  REQUIRE(f["variables"].size() == 22);
  CHECK(f["variables"][10] ==
        json{{"name", "V"}, {"causality", "parameter"}, {"variability", "fixed"}, {"type", "Real"}, {"unit", "m3"},
             {"start", 3000.0}});
}

TEST_CASE("fmu: the barn FMU's derivatives are the native plant's at hand-computed points") {
  // The points and values of the cowbarn plugin's own test.
  for (const char* name : {"barn_me2", "barn_me3"}) {
    INFO(name);
    auto barn = make(name, {{"disturbances", {"T_out", "n_cows", "q_co2_extra", "UA_extra"}}});
    double dx[2];
    const double x[] = {1000.0, 15.0}, u[] = {50.0, 20.0}, d[] = {5.0, 80.0, 0.0, 0.0};
    barn->derivatives(0.0, x, u, d, dx);
    CHECK(dx[0] == Approx(-495.0 / 3000.0).epsilon(1e-14));
    CHECK(dx[1] == Approx(-8465.0 / 3618000.0).epsilon(1e-14));
    const double x2[] = {600.0, 10.0}, u2[] = {0.0, 100.0}, d2[] = {0.0, 100.0, 0.002, 500.0};
    barn->derivatives(0.0, x2, u2, d2, dx);
    CHECK(dx[0] == Approx(6910.0 / 3000.0).epsilon(1e-14));
    CHECK(dx[1] == Approx(173970.0 / 3618000.0).epsilon(1e-14));
  }
}

TEST_CASE("fmu: parameters set the FMU's start values by name, and a mapping renames and overrides") {
  auto barn = make("barn_me2", {{"parameters", {{"V", 1500.0}}},
                                {"inputs", {json{{"variable", "u1"}, {"name", "fan"}, {"max", 80.0}}, "u2"}},
                                {"disturbances", {"T_out", "n_cows", "q_co2_extra", "UA_extra"}},
                                {"outputs", {"Q_air"}}});
  double dx[2];
  const double x[] = {1000.0, 15.0}, u[] = {50.0, 20.0};
  barn->derivatives(0.0, x, u, kNominal.data(), dx);
  CHECK(dx[0] == Approx(-495.0 / 1500.0).epsilon(1e-14));  // half the volume, twice the rate
  const auto d = barn->describe();
  CHECK(d["inputs"][0]["name"] == "fan");
  CHECK(d["inputs"][0]["max"] == 80.0);
  CHECK(d["outputs"] == json::array({json{{"name", "Q_air"}, {"unit", "m3/s"}}}));
  double y = 0;
  barn->outputs(0.0, x, u, kNominal.data(), &y);
  CHECK(y == Approx(0.5 + 14.5 * 0.5));
}

TEST_CASE("fmu: two instances of one FMU in one process share no state") {
  auto a = make("barn_me2", {{"parameters", {{"V", 1000.0}}}, {"disturbances", kBarnDisturbances}});
  auto b = make("barn_me2", {{"disturbances", kBarnDisturbances}});
  const double x[] = {1000.0, 15.0}, u[] = {50.0, 20.0};
  const double u_other[] = {100.0, 100.0}, x_other[] = {500.0, -10.0};
  double da[2], db[2], da_again[2];
  a->derivatives(0.0, x, u, kNominal.data(), da);
  b->derivatives(0.0, x_other, u_other, kNominal.data(), db);  // b's states and inputs do not reach a
  a->derivatives(0.0, x, u, kNominal.data(), da_again);
  CHECK(da[0] == da_again[0]);
  CHECK(da[1] == da_again[1]);
  CHECK(da[0] == Approx(-495.0 / 1000.0).epsilon(1e-14));  // a's own volume
  double db_same[2];
  b->derivatives(0.0, x, u, kNominal.data(), db_same);
  CHECK(db_same[0] == Approx(-495.0 / 3000.0).epsilon(1e-14));
}

TEST_CASE("fmu: the unpacked archive lives in a private folder that goes with the instance") {
  const fs::path tmp = fs::temp_directory_path() / ("arcmas-fmu-test-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  ::setenv("TMPDIR", tmp.c_str(), 1);
  auto count = [&] { return std::distance(fs::directory_iterator(tmp), fs::directory_iterator{}); };
  {
    auto a = make("barn_me2");
    auto b = make("barn_me2");
    CHECK(count() == 2);
  }
  CHECK(count() == 0);
  CHECK(refusal("bad_guid").first == "fmu");
  CHECK(count() == 0);  // also after a refusal
  if (old) ::setenv("TMPDIR", saved.c_str(), 1); else ::unsetenv("TMPDIR");
  fs::remove_all(tmp);
}

TEST_CASE("fmu: bad archives are refused at the fmu key, each with its reason") {
  struct Case {
    const char* fmu;
    const char* says;
    json params;
  };
  const std::vector<Case> cases{
      {"bad_not_a_zip", "not a zip archive", json::object()},
      {"bad_traversal", "'../escaped.txt' would unpack outside the FMU's folder", json::object()},
      {"bad_bomb", "unpack to more than 1048576 bytes", json{{"max_unpacked_mib", 1}}},
      {"bad_no_xml", "no modelDescription.xml", json::object()},
      {"bad_malformed", "modelDescription.xml is not well-formed XML", json::object()},
      {"bad_no_binary", "no binary for this platform", json::object()},
      {"bad_missing_function", "lacks the FMI function fmi2GetDerivatives", json::object()},
      {"bad_guid", "fmi2Instantiate returned NULL", json::object()},
      {"no_such_file", "no such file", json::object()},
  };
  for (const auto& c : cases) {
    INFO(c.fmu);
    const auto [key, message] = refusal(c.fmu, c.params);
    CHECK(key == "fmu");
    CHECK_THAT(message, Catch::Contains(c.says));
  }
  // The GUID's refusal quotes the FMU's own log message.
  CHECK_THAT(refusal("bad_guid").second, Catch::Contains("is not this binary's"));
  // The bomb's bound is a parameter: with room enough it unpacks (and then
  // has no binary).
  CHECK_THAT(refusal("bad_bomb", {{"max_unpacked_mib", 16}}).second, Catch::Contains("no binary for this platform"));
}

TEST_CASE("fmu: entry names that climb out of the folder are unsafe") {
  using arcmas::plugins::fmu::safe_entry_name;
  CHECK(safe_entry_name("modelDescription.xml"));
  CHECK(safe_entry_name("binaries/linux64/x.so"));
  CHECK(safe_entry_name("resources/a..b"));
  CHECK_FALSE(safe_entry_name("../x"));
  CHECK_FALSE(safe_entry_name("resources/../../x"));
  CHECK_FALSE(safe_entry_name("/etc/passwd"));
  CHECK_FALSE(safe_entry_name("a\\..\\b"));
  CHECK_FALSE(safe_entry_name("C:/x"));
  CHECK_FALSE(safe_entry_name(""));
}

TEST_CASE("fmu: a mapping that does not fit the FMU is refused at its key") {
  {
    const auto [key, message] = refusal("barn_me2", {{"inputs", {"u1", "fan"}}});
    CHECK(key == "inputs.1");
    CHECK_THAT(message, Catch::Contains("has no variable 'fan'") && Catch::Contains("expected one of"));
  }
  {
    const auto [key, message] = refusal("barn_me2", {{"inputs", {json{{"variable", "V"}}}}});
    CHECK(key == "inputs.0.variable");
    CHECK_THAT(message, Catch::Contains("causality 'parameter'"));
  }
  {
    const auto [key, message] = refusal("stiff", {{"inputs", {"hold"}}});
    CHECK(key == "inputs.0");
    CHECK_THAT(message, Catch::Contains("is a Boolean variable; a plant input must be a Real"));
  }
  {
    const auto [key, message] = refusal("barn_me2", {{"states", {"C", "u1"}}});
    CHECK(key == "states.1");
    CHECK_THAT(message, Catch::Contains("not a continuous state"));
  }
  {
    const auto [key, message] = refusal("barn_me2", {{"states", {"T"}}});
    CHECK(key == "states");
    CHECK_THAT(message, Catch::Contains("lacks C"));
  }
  {
    const auto [key, message] = refusal("barn_me2", {{"parameters", {{"volume", 2.0}}}});
    CHECK(key == "parameters.volume");
    CHECK_THAT(message, Catch::Contains("has no variable 'volume'"));
  }
  {
    const auto [key, message] = refusal("barn_me2", {{"parameters", {{"V", true}}}});
    CHECK(key == "parameters.V");
    CHECK_THAT(message, Catch::Contains("expected a number"));
  }
  {
    const auto [key, message] = refusal("barn_me2", {{"interface", "co_simulation"}});
    CHECK(key == "interface");
    CHECK_THAT(message, Catch::Contains("offers no co_simulation interface"));
  }
}

TEST_CASE("fmu: a NaN derivative is an error naming the FMU, the function, the time and the state") {
  auto barn = make("bad_nan");
  const double x[] = {1000.0, 15.0}, u[] = {50.0, 20.0};
  double dx[2];
  CHECK_NOTHROW(barn->derivatives(99.0, x, u, kNominal.data(), dx));
  CHECK_THROWS_WITH(barn->derivatives(100.0, x, u, kNominal.data(), dx),
                    Catch::Contains("FMU 'barn': fmi2GetDerivatives at t = 100 s gave nan for the derivative of 'C'"));
}

TEST_CASE("fmu: the bouncing ball's state events, located on its indicator, fall at the analytic times") {
  auto ball = make("bouncing_ball");
  const auto d = ball->describe();
  REQUIRE(d["event_indicators"] == 1);
  const double g = 9.81, e = 0.7, h0 = 1.0;
  std::array<double, 2> x{h0, 0.0};
  REQUIRE(d["states"][0]["guess"] == h0);  // h = h0 after initialisation
  const double* none = nullptr;
  auto first = ball->event_update(0.0, x.data(), none, none);
  CHECK(first.has_next_time == 0);
  CHECK(first.states_changed == 0);

  // Between bounces the motion is a parabola, which RK4 integrates exactly:
  // step 1 ms, and locate a sign change of the indicator by bisection.
  auto advance = [&](const std::array<double, 2>& s, double t, double h) {
    auto f = [&](const std::array<double, 2>& y) {
      std::array<double, 2> dy{};
      ball->derivatives(t, y.data(), none, none, dy.data());
      return dy;
    };
    const auto k1 = f(s);
    const auto k2 = f({s[0] + h / 2 * k1[0], s[1] + h / 2 * k1[1]});
    const auto k3 = f({s[0] + h / 2 * k2[0], s[1] + h / 2 * k2[1]});
    const auto k4 = f({s[0] + h * k3[0], s[1] + h * k3[1]});
    return std::array<double, 2>{s[0] + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
                                 s[1] + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])};
  };
  auto indicator = [&](const std::array<double, 2>& s, double t) {
    double z = 0;
    ball->event_indicators(t, s.data(), none, none, &z);
    return z;
  };
  double t = 0.0, t_event = std::sqrt(2 * h0 / g), v_hit = g * t_event;
  const double step = 1e-3;
  for (int bounce = 0; bounce < 4; ++bounce) {
    double z = indicator(x, t);
    double peak = x[0];
    for (int steps = 0;; ++steps) {
      REQUIRE(steps < 10000);  // a bounce within 10 s
      auto next = advance(x, t, step);
      const double z_next = indicator(next, t + step);
      if (z > 0 && z_next <= 0) {
        double lo = 0, hi = step;
        for (int i = 0; i < 60; ++i) {
          const double mid = (lo + hi) / 2;
          (indicator(advance(x, t, mid), t + mid) > 0 ? lo : hi) = mid;
        }
        x = advance(x, t, hi);
        t += hi;
        break;
      }
      x = next;
      t += step;
      z = z_next;
      peak = std::max(peak, x[0]);
    }
    INFO("bounce " << bounce);
    CHECK(t == Approx(t_event).margin(1e-6));
    CHECK(peak == Approx(bounce == 0 ? h0 : (v_hit * v_hit) / (2 * g)).margin(1e-6));
    const double v_before = x[1];
    const auto ev = ball->event_update(t, x.data(), none, none);
    CHECK(ev.states_changed == 1);
    CHECK(x[0] == 0.0);
    CHECK(x[1] == Approx(-e * v_before).epsilon(1e-12));
    CHECK(x[1] == Approx(e * v_hit).margin(1e-6));
    // the next bounce: up and down again at e times the speed
    v_hit *= e;
    t_event += 2 * v_hit / g;
  }
}

TEST_CASE("fmu: the staircase's counter changes exactly at the time events it announces") {
  auto stairs = make("staircase", {{"outputs", {"count"}}});
  double x = 0.0, count = -1.0;
  const double* none = nullptr;
  auto ev = stairs->event_update(0.0, &x, none, none);
  REQUIRE(ev.has_next_time == 1);
  CHECK(ev.next_time_s == 1.5);
  stairs->outputs(0.0, &x, none, none, &count);
  CHECK(count == 0.0);
  double t = 0.0;
  for (int k = 1; k <= 5; ++k) {
    const double t_next = ev.next_time_s;
    CHECK(t_next == Approx(1.5 * k).epsilon(1e-15));
    // just before the event the counter has not moved; x integrates it
    x += count * (t_next - t);
    stairs->outputs(t_next - 1e-6, &x, none, none, &count);
    CHECK(count == k - 1);
    ev = stairs->event_update(t_next, &x, none, none);
    stairs->outputs(t_next, &x, none, none, &count);
    CHECK(count == k);
    double dx = 0;
    stairs->derivatives(t_next, &x, none, none, &dx);
    CHECK(dx == k);
    t = t_next;
  }
  CHECK(x == Approx(1.5 * (0 + 1 + 2 + 3 + 4)));
}

TEST_CASE("fmu: the stiff model's derivatives, and a Boolean set by name") {
  auto stiff = make("stiff", {{"parameters", {{"k_fast", 500.0}}}});
  const auto d = stiff->describe();
  REQUIRE(d["inputs"].size() == 1);  // the Boolean input is no MV
  CHECK(d["inputs"][0] == json{{"name", "u"}, {"unit", "-"}, {"min", -10.0}, {"max", 10.0}, {"nominal", 0.0}});
  const double x[] = {2.0, 0.5}, u[] = {3.0};
  double dx[2];
  stiff->derivatives(0.0, x, u, nullptr, dx);
  CHECK(dx[0] == Approx(-500.0 * 1.5 + 3.0));
  CHECK(dx[1] == Approx(1.5 - 0.5));
  auto held = make("stiff", {{"parameters", {{"hold", true}}}});
  held->derivatives(0.0, x, u, nullptr, dx);
  CHECK(dx[0] == Approx(-1000.0 * 1.5));  // hold cuts u
  CHECK(refusal("stiff", {{"parameters", {{"hold", 1}}}}).second == "FMU variable 'hold' is a Boolean; expected true or false");
}

TEST_CASE("fmu: through the vtable, the co-simulation barn steps itself and matches the integrated model") {
  const auto* desc = arcmas_plugin_entry();
  REQUIRE(desc->kind == ARCMAS_KIND_PLANT);
  const auto& vt = plant_vtable();
  REQUIRE(vt.do_step != nullptr);
  REQUIRE(vt.event_update != nullptr);
  REQUIRE(vt.event_indicators != nullptr);
  REQUIRE(vt.outputs != nullptr);
  Recorder rec;
  const json params{{"fmu", fmu_file("barn_cs2")},
                    {"states", {"C", "T"}},
                    {"disturbances", {"T_out", "n_cows", "q_co2_extra", "UA_extra"}},
                    {"parameters", {{"C", 1000.0}, {"T", 10.0}, {"Q_min", 0.1}, {"UA", 2000.0}}}};
  arcmas_instance cs = desc->create(&rec.host, params.dump().c_str(), R"({"name":"barn","seed":1,"sample_period_s":2})");
  REQUIRE(cs != nullptr);
  const auto d = json::parse(vt.describe(cs));
  CHECK(d["stepping"] == "self");
  CHECK(d["steady_state"] == false);
  CHECK(d["fmu"]["interface"] == "co_simulation");

  // The reference: the model-exchange barn with the same parameters, its
  // actuator lags (20 s) added here, integrated by RK4 at 10 ms.
  auto me = make("barn_me2", {{"parameters", {{"Q_min", 0.1}, {"UA", 2000.0}}}, {"disturbances", kBarnDisturbances}});
  std::array<double, 4> ref{1000.0, 10.0, 50.0, 0.0};  // C, T, u1_act, u2_act
  auto rates = [&](const std::array<double, 4>& s, const double* cmd, const double* dist) {
    std::array<double, 4> k{};
    me->derivatives(0.0, s.data(), s.data() + 2, dist, k.data());
    k[2] = (cmd[0] - s[2]) / 20.0;
    k[3] = (cmd[1] - s[3]) / 20.0;
    return k;
  };
  double x[2] = {1000.0, 10.0};
  double worst_C = 0, worst_T = 0;
  for (int step = 0; step < 1000; ++step) {
    const double t = 2.0 * step;
    const double cmd[2] = {step < 300 ? 20.0 : (step < 600 ? 90.0 : 40.0), step < 450 ? 60.0 : 0.0};
    const double dist[4] = {step < 500 ? 0.0 : -15.0, 80.0, 0.0, 0.0};
    REQUIRE(vt.do_step(cs, t, 2.0, x, cmd, dist) == ARCMAS_OK);
    for (int i = 0; i < 200; ++i) {
      const double h = 0.01;
      auto add = [&](const std::array<double, 4>& a, const std::array<double, 4>& k, double f) {
        return std::array<double, 4>{a[0] + f * k[0], a[1] + f * k[1], a[2] + f * k[2], a[3] + f * k[3]};
      };
      const auto k1 = rates(ref, cmd, dist);
      const auto k2 = rates(add(ref, k1, h / 2), cmd, dist);
      const auto k3 = rates(add(ref, k2, h / 2), cmd, dist);
      const auto k4 = rates(add(ref, k3, h), cmd, dist);
      for (int j = 0; j < 4; ++j) ref[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    }
    worst_C = std::max(worst_C, std::abs(x[0] - ref[0]));
    worst_T = std::max(worst_T, std::abs(x[1] - ref[1]));
  }
  INFO("worst |dC| = " << worst_C << " ppm, worst |dT| = " << worst_T << " K");
  CHECK(worst_C < 0.05);
  CHECK(worst_T < 0.005);
  CHECK(std::abs(x[0] - 1000.0) > 10.0);  // it moved

  // A step from a time that is not the FMU's: the FMU refuses it, and the
  // error names the model, the function, the time and the FMU's message,
  // which also reached the host's log.
  const double cmd[2] = {50.0, 0.0}, dist[4] = {0.0, 80.0, 0.0, 0.0};
  REQUIRE(vt.do_step(cs, 7.0, 2.0, x, cmd, dist) == ARCMAS_ERROR);
  const std::string why = desc->last_error(cs);
  CHECK_THAT(why, Catch::Contains("FMU 'barn_cs': fmi2DoStep at t = 7 s returned Error: the communication point is "
                                  "not the FMU's time"));
  REQUIRE_FALSE(rec.logs.empty());
  CHECK_THAT(rec.logs.back(), Catch::Contains("the communication point is not the FMU's time"));
  desc->destroy(cs);  // frees the instance after its failure
}

TEST_CASE("fmu: a co-simulation FMU refuses initial states it does not start from") {
  const auto* desc = arcmas_plugin_entry();
  const auto& vt = plant_vtable();
  Recorder rec;
  const json params{{"fmu", fmu_file("barn_cs2")}, {"states", {"C", "T"}}, {"inputs", {"u1", "u2"}}};
  arcmas_instance cs = desc->create(&rec.host, params.dump().c_str(), R"({"name":"barn","seed":1,"sample_period_s":2})");
  REQUIRE(cs != nullptr);
  double x[2] = {800.0, 5.0};
  const double u[2] = {50.0, 0.0};
  // no disturbances mapped: the FMU's inputs keep their start values
  CHECK(vt.do_step(cs, 0.0, 2.0, x, u, nullptr) == ARCMAS_ERROR);
  CHECK_THAT(std::string(desc->last_error(cs)), Catch::Contains("starts state 'C' at 800") &&
                                                    Catch::Contains("starts it at 420"));
  desc->destroy(cs);
}

TEST_CASE("fmu: through the vtable, a refused FMU reaches the host as a parameter error at its key") {
  const auto* desc = arcmas_plugin_entry();
  Recorder rec;
  const json params{{"fmu", fmu_file("stiff")}, {"inputs", {"hold"}}};
  arcmas_instance h = desc->create(&rec.host, params.dump().c_str(), R"({"name":"p","seed":1,"sample_period_s":2})");
  CHECK(h == nullptr);
  REQUIRE(rec.param_errors.size() == 1);
  CHECK(rec.param_errors[0].first == "inputs.0");
}

TEST_CASE("fmu: a communication step divides the host's step into FMU steps") {
  const auto* desc = arcmas_plugin_entry();
  const auto& vt = plant_vtable();
  Recorder rec;
  auto with_step = [&](const json& step) {
    json params{{"fmu", fmu_file("barn_cs2")}, {"states", {"C", "T"}}, {"inputs", {"u1", "u2"}},
                {"disturbances", kBarnDisturbances}, {"parameters", {{"C", 1000.0}, {"T", 10.0}, {"substep", 2.0}}}};
    if (!step.is_null()) params["communication_step"] = step;
    return desc->create(&rec.host, params.dump().c_str(), R"({"name":"barn","seed":1,"sample_period_s":2})");
  };
  // With an internal step as long as the communication step, the FMU's
  // accuracy shows how many steps it took: 0.5 s steps land closer to the
  // fine reference than one 2 s step.
  arcmas_instance one = with_step(nullptr), four = with_step("0.5 s");
  REQUIRE(one != nullptr);
  REQUIRE(four != nullptr);
  auto fine = make("barn_cs2", {{"states", {"C", "T"}}, {"inputs", {"u1", "u2"}}, {"disturbances", kBarnDisturbances},
                                {"parameters", {{"C", 1000.0}, {"T", 10.0}, {"substep", 0.01}}}});
  double x1[2] = {1000.0, 10.0}, x4[2] = {1000.0, 10.0}, xf[2] = {1000.0, 10.0};
  const double u[2] = {100.0, 100.0}, d[4] = {-20.0, 80.0, 0.0, 0.0};
  for (int k = 0; k < 30; ++k) {
    REQUIRE(vt.do_step(one, 2.0 * k, 2.0, x1, u, d) == ARCMAS_OK);
    REQUIRE(vt.do_step(four, 2.0 * k, 2.0, x4, u, d) == ARCMAS_OK);
    fine->do_step(2.0 * k, 2.0, xf, u, d);
  }
  const double e1 = std::abs(x1[0] - xf[0]), e4 = std::abs(x4[0] - xf[0]);
  INFO("error with one step " << e1 << ", with four " << e4);
  CHECK(e4 < e1 / 50);  // RK4: a quarter of the step, about 1/256 of the error
  desc->destroy(one);
  desc->destroy(four);
  // it must divide the sample period, and it is for co-simulation only
  CHECK(with_step("0.7 s") == nullptr);
  REQUIRE_FALSE(rec.param_errors.empty());
  CHECK(rec.param_errors.back().first == "communication_step");
  CHECK_THAT(rec.param_errors.back().second, Catch::Contains("must divide the sample period (2 s)"));
  CHECK(refusal("barn_me2", {{"communication_step", 1.0}}).first == "communication_step");
}
