#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "cowbarn.hpp"
#include "cowbarn_schema.hpp"

using arcmas::plugins::CowBarn;
using nlohmann::json;
namespace sdk = arcmas::sdk;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {
CowBarn make(const json& params = json::object()) {
  sdk::Host host(nullptr);
  return CowBarn(sdk::Params(params), sdk::Context(json{{"name", "barn"}}), host);
}
const json kCaseIIB{{"Q_min", 0.1}, {"P_h", 50000}, {"UA", 2000}};
}  // namespace

TEST_CASE("cowbarn: describe") {
  auto barn = make({{"T_out", -3.0}});
  auto d = barn.describe();
  CHECK(d["states"][0]["name"] == "C");
  CHECK(d["states"][1]["unit"] == "degC");
  CHECK(d["inputs"][0]["name"] == "u1");
  CHECK(d["inputs"][1]["name"] == "u2");
  REQUIRE(d["disturbances"].size() == 4);
  CHECK(d["inputs"][0]["min"] == 0.0);
  CHECK(d["inputs"][1]["max"] == 100.0);
  CHECK(d["inputs"][1]["nominal"] == 0.0);          // the heater starts off unless a scenario says otherwise
  CHECK_FALSE(d["inputs"][0].contains("nominal"));  // the fan's start is the scenario's (u0)
  CHECK(d["disturbances"][0] == json{{"name", "T_out"}, {"unit", "degC"}, {"nominal", -3.0}, {"format", ".1f"}});
  CHECK(d["disturbances"][1]["nominal"] == 80.0);
  CHECK(d["disturbances"][2]["name"] == "q_co2_extra");
  CHECK(d["disturbances"][3]["name"] == "UA_extra");
  STATIC_REQUIRE(sdk::has_analytic_jacobian<CowBarn>);
}

TEST_CASE("cowbarn: derivatives at hand-computed points") {
  auto barn = make();
  double dx[2];
  {
    // Q_air = 0.5 + 14.5*0.5 = 7.75
    // dC = (4000 + 7.75*(420 - 1000))/3000 = -495/3000
    // dT = (80000 + 20000 - 1206*7.75*10 - 1500*10)/(1206*3000) = -8465/3618000
    const double x[] = {1000.0, 15.0}, u[] = {50.0, 20.0}, d[] = {5.0, 80.0, 0.0, 0.0};
    barn.derivatives(0.0, x, u, d, dx);
    CHECK(dx[0] == Approx(-495.0 / 3000.0));
    CHECK(dx[1] == Approx(-8465.0 / 3618000.0));
  }
  {
    // Disturbances away from nominal; fan off: Q_air = 0.5.
    // dC = (1e6*(100*5e-5 + 0.002) + 0.5*(420 - 600))/3000 = 6910/3000
    // dT = (100000 + 100000 - 1206*0.5*10 - (1500 + 500)*10)/3618000 = 173970/3618000
    const double x[] = {600.0, 10.0}, u[] = {0.0, 100.0}, d[] = {0.0, 100.0, 0.002, 500.0};
    barn.derivatives(0.0, x, u, d, dx);
    CHECK(dx[0] == Approx(6910.0 / 3000.0));
    CHECK(dx[1] == Approx(173970.0 / 3618000.0));
  }
}

TEST_CASE("cowbarn: Case IIB steady state at u1 = 50, u2 = 0, T_out = 0") {
  auto barn = make(kCaseIIB);
  const double Q_air = 0.1 + 14.9 * 0.5;  // 7.55
  const double C = 420.0 + 80 * 5e-5 * 1e6 / Q_air;
  const double T = 80000.0 / (1.2 * 1005 * Q_air + 2000.0);
  const double x[] = {C, T}, u[] = {50.0, 0.0}, d[] = {0.0, 80.0, 0.0, 0.0};
  double dx[2];
  barn.derivatives(0.0, x, u, d, dx);
  CHECK(dx[0] == Approx(0.0).margin(1e-12));
  CHECK(dx[1] == Approx(0.0).margin(1e-12));
}

TEST_CASE("cowbarn: analytic Jacobian matches central differences") {
  // Columns: C, T, u1, u2 (states first, then inputs).
  auto barn = make(kCaseIIB);
  const std::array<double, 2> u0 = {37.0, 62.0};
  const double d[] = {-4.0, 75.0, 0.001, 300.0};
  for (auto x0 : {std::array<double, 2>{800.0, 12.0}, std::array<double, 2>{2500.0, -1.0}}) {
    double jac[8];
    REQUIRE(barn.jacobian(0.0, x0.data(), u0.data(), d, jac));
    for (int j = 0; j < 4; ++j) {
      auto xp = x0, xm = x0;
      auto up = u0, um = u0;
      double h;
      if (j < 2) {
        h = 1e-4 * std::max(1.0, std::abs(x0[j]));
        xp[j] += h;
        xm[j] -= h;
      } else {
        h = 1e-3;
        up[j - 2] += h;
        um[j - 2] -= h;
      }
      double fp[2], fm[2];
      barn.derivatives(0.0, xp.data(), up.data(), d, fp);
      barn.derivatives(0.0, xm.data(), um.data(), d, fm);
      for (int i = 0; i < 2; ++i) {
        const double fd = (fp[i] - fm[i]) / (2 * h);
        INFO("d f" << i << " / d column " << j);
        CHECK(jac[i * 4 + j] == Approx(fd).margin(1e-12));
      }
    }
  }
}

TEST_CASE("cowbarn: parameter errors") {
  auto key_of = [](const json& p) -> std::string {
    try {
      make(p);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return "<no error>";
  };
  CHECK(key_of(json::object()) == "<no error>");
  CHECK(key_of({{"V", -3000}}) == "V");
  CHECK(key_of({{"V", 0}}) == "V");
  CHECK(key_of({{"rho", 0}}) == "rho");
  CHECK(key_of({{"Q_min", -0.1}}) == "Q_min");
  CHECK(key_of({{"n_cows", -1}}) == "n_cows");
  CHECK(key_of({{"UA", -1}}) == "UA");
  CHECK(key_of({{"Q_max", 0.2}}) == "Q_max");  // below the default Q_min
  CHECK(key_of({{"T_out", -20}}) == "<no error>");
  CHECK(key_of({{"V", "big"}}) == "V");
}

TEST_CASE("cowbarn: the defaults are the schema's, and Q_max below Q_min names the key that moved") {
  const json schema = json::parse(cowbarn_param_schema);
  auto barn = make();
  const auto d = barn.describe();
  CHECK(d["states"][0]["guess"] == schema["properties"]["C_out"]["default"]);
  CHECK(d["disturbances"][0]["nominal"] == schema["properties"]["T_out"]["default"]);
  CHECK(d["disturbances"][1]["nominal"] == schema["properties"]["n_cows"]["default"]);
  auto key_of = [](const json& p) -> std::string {
    try {
      make(p);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return "<no error>";
  };
  CHECK(key_of({{"Q_min", 20}}) == "Q_min");                 // above the default Q_max
  CHECK(key_of({{"Q_min", 20}, {"Q_max", 15}}) == "Q_min");  // Q_max as it is by default
  CHECK(key_of({{"Q_min", 2}, {"Q_max", 1}}) == "Q_max");
}

TEST_CASE("cowbarn: through the C ABI") {
  const arcmas_plugin_descriptor* desc = arcmas_plugin_entry();
  REQUIRE(desc->kind == ARCMAS_KIND_PLANT);
  CHECK(std::string(desc->name) == "cowbarn");
  CHECK(json::parse(desc->param_schema)["additionalProperties"] == false);
  arcmas_host host{sizeof(arcmas_host), nullptr, nullptr, nullptr, nullptr, nullptr};
  arcmas_instance h = desc->create(&host, "{}", R"({"name":"barn"})");
  REQUIRE(h != nullptr);
  auto* vt = static_cast<const arcmas_plant_vtable*>(desc->vtable);
  // The pointer alone says there is an analytic Jacobian; describe() does not.
  REQUIRE(vt->jacobian != nullptr);
  CHECK_FALSE(json::parse(vt->describe(h)).contains("jacobian"));
  const double x[] = {1000.0, 15.0}, u[] = {50.0, 20.0}, d[] = {5.0, 80.0, 0.0, 0.0};
  double jac[8];
  CHECK(vt->jacobian(h, 0.0, x, u, d, jac) == ARCMAS_OK);
  CHECK(jac[0] == Approx(-7.75 / 3000.0));
  CHECK(jac[5] == Approx(-(1206.0 * 7.75 + 1500.0) / 3618000.0));
  CHECK(jac[7] == Approx(1000.0 / 3618000.0));
  desc->destroy(h);
}
