// What the linearised quadruple tank says at the paper's two operating
// points, computed from the plugin's own Jacobian and its own step
// responses: the transmission zeros, the relative gain array that pairs
// the loops, and the SIMC tunings of the paired loops that
// scenarios/quadtank/*_pi.yaml use.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "quadtank.hpp"

using arcmas::plugins::QuadTank;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

struct Point {
  const char* name;
  double v0;  // the paper's pump voltages there [V]
};
constexpr Point kMinimumPhase{"minimum_phase", 3.00};
constexpr Point kNonminimumPhase{"nonminimum_phase", 3.15};

QuadTank make(const Point& point) {
  sdk::Host host(nullptr);
  return QuadTank(sdk::Params(json{{"operating_point", point.name}}), sdk::Context(json{{"name", "tanks"}}),
                  host);
}

using Gain = std::array<std::array<double, 2>, 2>;  // [output h1,h2][input v1,v2], cm/V

/** G(s) = C (sI - A)^-1 B at real s for the Jacobian at the steady state,
 *  with the levels h1 and h2 as outputs; (sI - A) is solved by Gaussian
 *  elimination with partial pivoting. */
Gain transfer(QuadTank& p, const Point& point, double s) {
  const auto h = p.steady_state(point.v0, point.v0);
  const std::array<double, 2> u{point.v0, point.v0};
  const std::array<double, 4> d{0, 0, 0, 0};
  std::array<double, 24> J{};
  p.jacobian(0, h.data(), u.data(), d.data(), J.data());
  // Augmented [sI - A | B], 4 x 6.
  std::array<std::array<double, 6>, 4> M{};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 6; ++c) M[r][c] = (c < 4 ? (r == c ? s : 0.0) - J[r * 6 + c] : J[r * 6 + c]);
  for (int c = 0; c < 4; ++c) {
    int piv = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(M[r][c]) > std::fabs(M[piv][c])) piv = r;
    std::swap(M[c], M[piv]);
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      const double f = M[r][c] / M[c][c];
      for (int k = c; k < 6; ++k) M[r][k] -= f * M[c][k];
    }
  }
  Gain G{};
  for (int y = 0; y < 2; ++y)
    for (int j = 0; j < 2; ++j) G[y][j] = M[y][4 + j] / M[y][y];
  return G;
}

double det(const Gain& G) { return G[0][0] * G[1][1] - G[0][1] * G[1][0]; }

/** The real zeros of det G(s) in (lo, hi), by a sign scan and bisection. */
std::vector<double> real_zeros(QuadTank& p, const Point& point, double lo, double hi) {
  std::vector<double> z;
  const int n = 4000;
  double a = lo, fa = det(transfer(p, point, a));
  for (int i = 1; i <= n; ++i) {
    double b = lo + (hi - lo) * i / n, fb = det(transfer(p, point, b));
    if ((fa < 0) != (fb < 0)) {
      double l = a, r = b, fl = fa;
      for (int k = 0; k < 100; ++k) {
        const double m = 0.5 * (l + r), fm = det(transfer(p, point, m));
        if ((fm < 0) == (fl < 0))
          l = m, fl = fm;
        else
          r = m;
      }
      z.push_back(0.5 * (l + r));
    }
    a = b, fa = fb;
  }
  return z;
}

/** lambda_11 of the relative gain array of the steady-state gain. */
double rga11(const Gain& G0) { return 1.0 / (1.0 - G0[0][1] * G0[1][0] / (G0[0][0] * G0[1][1])); }

/** A first-order-plus-dead-time fit of the open-loop response of level
 *  `out` to a 0.1 V step in pump `in` from the steady state (RK4, 0.05 s):
 *  the gain from the final change, tau and theta by the two-point method
 *  (tau = 1.5 (t63 - t28), theta = t63 - tau, at least 0). */
struct Fit {
  double K, tau, theta;
};
Fit step_fit(QuadTank& p, const Point& point, int in, int out) {
  const double dt = 0.05, du = 0.1, T = 3000;
  auto x = p.steady_state(point.v0, point.v0);
  const double y0 = x[out];
  std::array<double, 2> u{point.v0, point.v0};
  u[in] += du;
  const std::array<double, 4> d{0, 0, 0, 0};
  auto f = [&](const std::array<double, 4>& s) {
    std::array<double, 4> r{};
    p.derivatives(0, s.data(), u.data(), d.data(), r.data());
    return r;
  };
  std::vector<double> y{0.0};
  for (int n = 0; n < static_cast<int>(T / dt); ++n) {
    auto k1 = f(x), s = x;
    for (int i = 0; i < 4; ++i) s[i] = x[i] + dt / 2 * k1[i];
    auto k2 = f(s);
    for (int i = 0; i < 4; ++i) s[i] = x[i] + dt / 2 * k2[i];
    auto k3 = f(s);
    for (int i = 0; i < 4; ++i) s[i] = x[i] + dt * k3[i];
    auto k4 = f(s);
    for (int i = 0; i < 4; ++i) x[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    y.push_back(x[out] - y0);
  }
  const double final = y.back();
  auto crossing = [&](double share) {
    for (std::size_t n = 1; n < y.size(); ++n)
      if (y[n] >= share * final) return (n - 1 + (share * final - y[n - 1]) / (y[n] - y[n - 1])) * dt;
    return T;
  };
  const double t28 = crossing(0.283), t63 = crossing(0.632);
  const double tau = 1.5 * (t63 - t28);
  return {final / du, tau, std::max(0.0, t63 - tau)};
}

/** SIMC (Skogestad 2003) for a FOPDT model and closed-loop time tau_c:
 *  Kc = tau / (K (tau_c + theta)), Ti = min(tau, 4 (tau_c + theta)). */
std::pair<double, double> simc(const Fit& f, double tau_c) {
  return {f.tau / (f.K * (tau_c + f.theta)), std::min(f.tau, 4 * (tau_c + f.theta))};
}

}  // namespace

TEST_CASE("quadtank: the non-minimum-phase point has a transmission zero near +0.013 1/s") {
  auto p = make(kNonminimumPhase);
  const auto z = real_zeros(p, kNonminimumPhase, 1e-6, 0.5);
  REQUIRE(z.size() == 1);
  INFO("zero " << z[0] << " 1/s");
  CHECK(std::fabs(z[0] - 0.013) <= 0.0013);
  // The paper's closed form: (1 + s T3)(1 + s T4) = (1 - g1)(1 - g2) / (g1 g2),
  // T_i = A_i / a_i sqrt(2 h_i / g).
  const auto h = p.steady_state(3.15, 3.15);
  const double T3 = 28 / 0.071 * std::sqrt(2 * h[2] / 981), T4 = 32 / 0.057 * std::sqrt(2 * h[3] / 981);
  const double eta = (1 - 0.43) * (1 - 0.34) / (0.43 * 0.34);
  CHECK((1 + z[0] * T3) * (1 + z[0] * T4) == Approx(eta).epsilon(1e-6));
  // Along the zero's input direction the steady-state response of both
  // levels is not zero, so each shows the inverse response the e2e test
  // looks for: G(z) u = 0 with u = (-G12(z), G11(z)), one pump up, the other down.
  const auto Gz = transfer(p, kNonminimumPhase, z[0]);
  const std::array<double, 2> u{-Gz[0][1], Gz[0][0]};
  CHECK(Gz[1][0] * u[0] + Gz[1][1] * u[1] == Approx(0).margin(1e-9));
  CHECK(u[0] * u[1] < 0);
}

TEST_CASE("quadtank: the minimum-phase point has no zero in the right half-plane") {
  auto p = make(kMinimumPhase);
  CHECK(real_zeros(p, kMinimumPhase, 1e-6, 1.0).empty());
  // Both zeros solve (1 + s T3)(1 + s T4) = (1 - g1)(1 - g2) / (g1 g2) < 1,
  // whose roots are negative; det G vanishes at them.
  const auto h = p.steady_state(3.0, 3.0);
  const double T3 = 28 / 0.071 * std::sqrt(2 * h[2] / 981), T4 = 32 / 0.057 * std::sqrt(2 * h[3] / 981);
  const double eta = 0.3 * 0.4 / (0.7 * 0.6);
  const double b = T3 + T4, disc = std::sqrt(b * b - 4 * T3 * T4 * (1 - eta));
  for (double z : {(-b + disc) / (2 * T3 * T4), (-b - disc) / (2 * T3 * T4)}) {
    INFO("zero " << z << " 1/s");
    CHECK(z < 0);
    const auto G = transfer(p, kMinimumPhase, z);
    CHECK(std::fabs(det(G)) < 1e-9 * std::fabs(G[0][0] * G[1][1]));
  }
}

TEST_CASE("quadtank: the RGA pairs h1-v1, h2-v2 at P- and h1-v2, h2-v1 at P+") {
  auto m = make(kMinimumPhase);
  const double lm = rga11(transfer(m, kMinimumPhase, 0.0));
  INFO("P-: lambda11 = " << lm);
  // lambda11 = g1 g2 / (g1 + g2 - 1) for this structure.
  CHECK(lm == Approx(0.70 * 0.60 / (0.70 + 0.60 - 1)).epsilon(1e-9));  // 1.40: diagonal pairing
  auto n = make(kNonminimumPhase);
  const double ln = rga11(transfer(n, kNonminimumPhase, 0.0));
  INFO("P+: lambda11 = " << ln);
  CHECK(ln == Approx(0.43 * 0.34 / (0.43 + 0.34 - 1)).epsilon(1e-9));  // -0.64: off-diagonal pairing
  CHECK(1 - ln == Approx(1.636).epsilon(1e-3));
}

TEST_CASE("quadtank: SIMC from the model's step responses gives the tunings of the pi architectures") {
  // The YAML files give these values rounded to three digits; tau_c is 20 s
  // at P- (the paired responses have no delay, so tau_c is a choice: about a
  // third of the faster time constant) and 40 s at P+ (SIMC's tight rule
  // tau_c = theta gives 25 s and 36 s; 40 s, above both, stays clear of the
  // zero's 1/z = 78 s).
  struct Loop {
    const Point& point;
    int in, out;
    double tau_c, Kc, Ti;  // as in scenarios/quadtank/{minphase,nonminphase}_pi.yaml
  };
  for (const Loop& l : {Loop{kMinimumPhase, 0, 0, 20, 0.604, 63.4}, Loop{kMinimumPhase, 1, 1, 20, 0.801, 80.0},
                        Loop{kNonminimumPhase, 1, 0, 40, 0.268, 85.1},
                        Loop{kNonminimumPhase, 0, 1, 40, 0.316, 124.6}}) {
    auto p = make(l.point);
    const Fit f = step_fit(p, l.point, l.in, l.out);
    const auto [Kc, Ti] = simc(f, l.tau_c);
    INFO(l.point.name << " h" << l.out + 1 << " <- v" << l.in + 1 << ": K = " << f.K << " cm/V, tau = " << f.tau
                      << " s, theta = " << f.theta << " s; SIMC Kc = " << Kc << " V/cm, Ti = " << Ti << " s");
    CHECK(Kc == Approx(l.Kc).epsilon(0.005));
    CHECK(Ti == Approx(l.Ti).epsilon(0.005));
  }
}
