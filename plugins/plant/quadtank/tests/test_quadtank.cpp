// The quadruple-tank model: its description, its equations at hand-computed
// points, its bounds, its steady state against the closed form and the
// paper's table, and its Jacobian against finite differences.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>

#include "quadtank.hpp"

using arcmas::plugins::QuadTank;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

QuadTank make(const json& params = json::object()) {
  sdk::Host host(nullptr);
  return QuadTank(sdk::Params(params), sdk::Context(json{{"name", "tanks"}}), host);
}

const json kMinimumPhase{{"operating_point", "minimum_phase"}};
const json kNonminimumPhase{{"operating_point", "nonminimum_phase"}};

std::array<double, 4> rates(QuadTank& p, std::array<double, 4> h, std::array<double, 2> v,
                            std::array<double, 4> d = {0, 0, 0, 0}) {
  std::array<double, 4> r{};
  p.derivatives(0.0, h.data(), v.data(), d.data(), r.data());
  return r;
}

}  // namespace

TEST_CASE("quadtank: describe gives levels in cm, pump voltages in V over their range") {
  auto p = make();
  const auto d = p.describe();
  REQUIRE(d["states"].size() == 4);
  CHECK(d["states"][0]["name"] == "h1");
  CHECK(d["states"][3]["name"] == "h4");
  CHECK(d["states"][2]["unit"] == "cm");
  CHECK(d["states"][1]["min"] == 0.0);
  CHECK(d["states"][1]["max"] == 20.0);
  REQUIRE(d["inputs"].size() == 2);
  // The nominal command: the operating point's pump voltage (P-, the default: 3.00 V).
  CHECK(d["inputs"][0] == json{{"name", "v1"}, {"unit", "V"}, {"min", 0.0}, {"max", 10.0}, {"nominal", 3.0}, {"format", ".3f"}});
  CHECK(d["inputs"][1]["name"] == "v2");
  REQUIRE(d["disturbances"].size() == 4);
  CHECK(d["disturbances"][2] == json{{"name", "q_d3"}, {"unit", "cm3/s"}, {"nominal", 0.0}, {"format", ".2f"}});
  STATIC_REQUIRE(sdk::has_analytic_jacobian<QuadTank>);
  CHECK(make({{"v_max", 12.0}, {"h_max", 25.0}}).describe()["inputs"][1]["max"] == 12.0);
  CHECK(make({{"operating_point", "nonminimum_phase"}}).describe()["inputs"][1]["nominal"] == 3.15);
  CHECK(make({{"v_max", 2.0}}).describe()["inputs"][0]["nominal"] == 2.0);  // within the range
}

TEST_CASE("quadtank: the operating points select the paper's pump gains and valve splits") {
  const auto pm = make(kMinimumPhase);
  const auto& m = pm.constants();
  CHECK(m.k == std::array<double, 2>{3.33, 3.35});
  CHECK(m.gamma == std::array<double, 2>{0.70, 0.60});
  const auto pn = make(kNonminimumPhase);
  const auto& n = pn.constants();
  CHECK(n.k == std::array<double, 2>{3.14, 3.29});
  CHECK(n.gamma == std::array<double, 2>{0.43, 0.34});
  CHECK(n.A == std::array<double, 4>{28, 32, 28, 32});
  CHECK(n.a == std::array<double, 4>{0.071, 0.057, 0.071, 0.057});
  const auto po = make({{"operating_point", "nonminimum_phase"}, {"gamma1", 0.5}, {"k2", 3.0}});
  const auto& own = po.constants();
  CHECK(own.gamma == std::array<double, 2>{0.5, 0.34});
  CHECK(own.k == std::array<double, 2>{3.14, 3.0});
}

TEST_CASE("quadtank: bad parameters name their key") {
  auto key_of = [](const json& params) {
    try {
      make(params);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return std::string("(accepted)");
  };
  CHECK(key_of({{"operating_point", "P+"}}) == "operating_point");
  CHECK(key_of({{"gamma2", 1.5}}) == "gamma2");
  CHECK(key_of({{"A3", 0.0}}) == "A3");
  CHECK(key_of({{"k1", -1.0}}) == "k1");
}

TEST_CASE("quadtank: derivatives at a hand-computed point") {
  auto p = make(kMinimumPhase);
  // h = (8, 2, 2, 8) cm: sqrt(2 g h) = sqrt(15696) = 125.28368, sqrt(3924) = 62.641839.
  const double s8 = std::sqrt(2 * 981.0 * 8), s2 = std::sqrt(2 * 981.0 * 2);
  const auto r = rates(p, {8, 2, 2, 8}, {4, 5}, {1, 0, 0, -0.5});
  CHECK(r[0] == Approx((-0.071 * s8 + 0.071 * s2 + 0.70 * 3.33 * 4 + 1) / 28));
  CHECK(r[1] == Approx((-0.057 * s2 + 0.057 * s8 + 0.60 * 3.35 * 5) / 32));
  CHECK(r[2] == Approx((-0.071 * s2 + 0.40 * 3.35 * 5) / 28));
  CHECK(r[3] == Approx((-0.057 * s8 + 0.30 * 3.33 * 4 - 0.5) / 32));
}

TEST_CASE("quadtank: an empty tank has no outflow and no NaN, a full one spills") {
  auto p = make(kNonminimumPhase);
  // Empty tanks, pumps off, a draining disturbance: nothing moves below 0.
  auto r = rates(p, {0, 0, 0, 0}, {0, 0}, {-1, -1, -1, -1});
  for (double v : r) {
    CHECK_FALSE(std::isnan(v));
    CHECK(v == 0.0);
  }
  // A level a rounding error below zero: still finite, still held.
  r = rates(p, {-1e-12, 0, 0, 0}, {0, 0});
  CHECK(r[0] == 0.0);
  // An empty tank fills at its inflow alone.
  r = rates(p, {0, 0, 0, 0}, {2, 0});
  CHECK(r[0] == Approx(0.43 * 3.14 * 2 / 28));
  CHECK(r[3] == Approx(0.57 * 3.14 * 2 / 32));
  // At the rim a rising level stops; a falling one still falls.
  r = rates(p, {20, 5, 20, 5}, {0, 10});
  CHECK(r[2] == 0.0);  // inflow 0.66 * 32.9 cm3/s > outflow: spills
  r = rates(p, {20, 5, 10, 5}, {0, 0});
  CHECK(r[0] < 0.0);
  CHECK(r[2] < 0.0);
  // The Jacobian has no infinite slope at an empty tank.
  std::array<double, 24> J{};
  const std::array<double, 4> h{0, 0, 0, 0};
  const std::array<double, 2> v{1, 1};
  const std::array<double, 4> d{0, 0, 0, 0};
  p.jacobian(0, h.data(), v.data(), d.data(), J.data());
  for (double e : J) CHECK(std::isfinite(e));
}

TEST_CASE("quadtank: the closed-form steady state zeroes the derivatives and is near the paper's table") {
  struct Case {
    json params;
    double v0;
    std::array<double, 4> paper;  // Johansson (2000), Table 2, cm
  };
  for (const Case& c : {Case{kMinimumPhase, 3.00, {12.4, 12.7, 1.8, 1.4}},
                        Case{kNonminimumPhase, 3.15, {12.6, 13.0, 4.8, 4.9}}}) {
    INFO(c.params.dump());
    auto p = make(c.params);
    const auto h = p.steady_state(c.v0, c.v0);
    const auto r = rates(p, h, {c.v0, c.v0});
    for (int i = 0; i < 4; ++i) {
      INFO("h" << i + 1 << " = " << h[i] << " cm, paper " << c.paper[i] << " cm, rate " << r[i]);
      CHECK(std::fabs(r[i]) < 1e-12);
      CHECK(std::fabs(h[i] - c.paper[i]) <= 0.10 * c.paper[i]);
    }
  }
  // The values themselves (worked by hand from the equations above):
  // P-: h3 = (0.4 * 3.35 * 3 / 0.071)^2 / 1962.
  CHECK(make(kMinimumPhase).steady_state(3, 3)[2] == Approx(std::pow(0.4 * 3.35 * 3 / 0.071, 2) / 1962));
}

TEST_CASE("quadtank: the analytic Jacobian matches central differences") {
  for (const json& params : {kMinimumPhase, kNonminimumPhase}) {
    auto p = make(params);
    const std::array<double, 4> x{11.0, 13.5, 3.0, 5.5};
    const std::array<double, 2> u{3.2, 2.7};
    const std::array<double, 4> d{0.2, 0, 0.5, 0};
    std::array<double, 24> J{};
    REQUIRE(p.jacobian(0, x.data(), u.data(), d.data(), J.data()));
    for (int col = 0; col < 6; ++col) {
      auto xp = x, xm = x;
      auto up = u, um = u;
      const double step = 1e-6;
      if (col < 4) {
        xp[col] += step, xm[col] -= step;
      } else {
        up[col - 4] += step, um[col - 4] -= step;
      }
      std::array<double, 4> fp{}, fm{};
      p.derivatives(0, xp.data(), up.data(), d.data(), fp.data());
      p.derivatives(0, xm.data(), um.data(), d.data(), fm.data());
      for (int row = 0; row < 4; ++row) {
        INFO("row " << row << " col " << col);
        CHECK(J[row * 6 + col] == Approx((fp[row] - fm[row]) / (2 * step)).margin(1e-8));
      }
    }
  }
}
