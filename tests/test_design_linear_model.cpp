// The linear algebra of design/ (linear_model, interaction) on small
// systems built by hand whose answers are known in closed form, and the
// linearisation of the shipped plants against their own closed forms.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Dense>

#include "base/errors.hpp"
#include "design/interaction.hpp"
#include "design/linear_model.hpp"
#include "design/operating_point.hpp"
#include "design/plant_analysis.hpp"
#include "test_support.hpp"

using namespace arcmas::design;
using Catch::Matchers::Contains;
using Eigen::MatrixXd;

namespace {

LinearModel hand_built(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C) {
  LinearModel m;
  m.A = A;
  m.B = B;
  m.C = C;
  m.D = MatrixXd::Zero(C.rows(), B.cols());
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    m.states.push_back("x" + std::to_string(i + 1));
    m.state_units.push_back("");
  }
  for (Eigen::Index i = 0; i < B.cols(); ++i) {
    m.inputs.push_back("u" + std::to_string(i + 1));
    m.input_units.push_back("");
  }
  for (Eigen::Index i = 0; i < C.rows(); ++i) {
    m.outputs.push_back("y" + std::to_string(i + 1));
    m.output_units.push_back("");
  }
  return m;
}

// G(s) = [[1/(s+1), 1.5/(s+2)], [1.5/(s+2), 1/(s+1)]], one state per
// element (a minimal realisation: each pole's residue has rank 2).
// det G = ((s+2)^2 - 2.25 (s+1)^2) / ((s+1)^2 (s+2)^2): zeros where
// s + 2 = +-1.5 (s + 1), at s = +1 and s = -1.4.
LinearModel two_by_two_with_rhp_zero() {
  MatrixXd A = Eigen::Vector4d(-1, -2, -2, -1).asDiagonal();
  MatrixXd B(4, 2), C(2, 4);
  B << 1, 0, 0, 1.5, 1.5, 0, 0, 1;
  C << 1, 1, 0, 0, 0, 0, 1, 1;
  return hand_built(A, B, C);
}

}  // namespace

TEST_CASE("a 2x2 with a known right-half-plane zero: G(0), RGA, NI, condition number, poles, zeros", "[design]") {
  const LinearModel m = two_by_two_with_rhp_zero();
  const MatrixXd G = m.steady_state_gain();
  CHECK(G(0, 0) == Approx(1.0));
  CHECK(G(0, 1) == Approx(0.75));
  CHECK(G(1, 0) == Approx(0.75));
  CHECK(G(1, 1) == Approx(1.0));

  // lambda11 = 1 / (1 - g12 g21 / (g11 g22)) = 1 / (1 - 0.5625).
  const MatrixXd L = relative_gain_array(G);
  CHECK(L(0, 0) == Approx(1.0 / 0.4375));
  CHECK(L(1, 1) == Approx(1.0 / 0.4375));
  CHECK(L(0, 1) == Approx(1.0 - 1.0 / 0.4375));
  // NI = det G / (g11 g22) = 1 / lambda11 for the diagonal pairing; the
  // off-diagonal one: det / (g12 g21) = -0.4375 / 0.5625 < 0.
  CHECK(niederlinski_index(G, {0, 1}) == Approx(0.4375));
  CHECK(niederlinski_index(G, {1, 0}) == Approx(-0.4375 / 0.5625));
  // Singular values of [[1, .75], [.75, 1]]: 1.75 and 0.25.
  CHECK(condition_number(G) == Approx(7.0));

  const auto poles = m.poles();
  REQUIRE(poles.size() == 4);
  CHECK(poles[0].real() == Approx(-2.0));
  CHECK(poles[3].real() == Approx(-1.0));

  const auto zeros = m.transmission_zeros();
  REQUIRE(zeros.size() == 2);
  CHECK(zeros[0].real() == Approx(-1.4));
  CHECK(zeros[1].real() == Approx(1.0));
  CHECK(std::fabs(zeros[0].imag()) < 1e-9);
  CHECK(std::fabs(zeros[1].imag()) < 1e-9);
  CHECK_FALSE(right_half_plane(zeros[0], 2.0));
  CHECK(right_half_plane(zeros[1], 2.0));

  // Each element is first order: the 63.2 % time is its time constant.
  CHECK(m.input_index("u2") == 1);
  CHECK(m.output_index("y1") == 0);
  CHECK(m.output_index("x1") == 2);  // not an output: one past the last
  const auto f11 = m.step_features(0, 0);
  CHECK(f11.gain == Approx(1.0));
  CHECK(f11.t63_s == Approx(1.0).epsilon(1e-9));
  CHECK_FALSE(f11.inverse_response);
  CHECK(f11.overshoot == 0.0);
  const auto f12 = m.step_features(1, 0);
  CHECK(f12.gain == Approx(0.75));
  CHECK(f12.t63_s == Approx(0.5).epsilon(1e-9));
}

TEST_CASE("a SISO response with a right-half-plane zero goes the wrong way first", "[design]") {
  // y = -x1 + 1.5 x2, x1' = -x1 + u, x2' = -2 x2 + u:
  // G = (0.5 s - 0.5) / ((s+1)(s+2)), G(0) = -0.25, a zero at +1.
  MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << -1, 0, 0, -2;
  B << 1, 1;
  C << -1, 1.5;
  const LinearModel m = hand_built(A, B, C);
  const auto f = m.step_features(0, 0);
  CHECK(f.gain == Approx(-0.25));
  CHECK(f.inverse_response);
  const auto y = [&](double t) { return -(1 - std::exp(-t)) + 0.75 * (1 - std::exp(-2 * t)); };
  CHECK(y(f.t63_s) == Approx((1 - std::exp(-1.0)) * -0.25).epsilon(1e-9));
  const auto z = m.transmission_zeros();
  REQUIRE(z.size() == 1);
  CHECK(z[0].real() == Approx(1.0));
}

TEST_CASE("an underdamped pair overshoots, and its 63.2 % time is the first crossing", "[design]") {
  // y'' + 2 zeta w y' + w^2 y = w^2 u with w = 1, zeta = 0.2.
  MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, -1, -0.4;
  B << 0, 1;
  C << 1, 0;
  const auto f = hand_built(A, B, C).step_features(0, 0);
  CHECK(f.gain == Approx(1.0));
  // Peak overshoot exp(-pi zeta / sqrt(1 - zeta^2)).
  CHECK(f.overshoot == Approx(std::exp(-M_PI * 0.2 / std::sqrt(1 - 0.04))).epsilon(1e-3));
  CHECK(f.t63_s < M_PI / std::sqrt(1 - 0.04));  // before the first peak
}

TEST_CASE("an unstable or integrating plant has no step features or no steady-state gain", "[design]") {
  MatrixXd A(1, 1), B(1, 1), C(1, 1);
  A << 0.1;
  B << 1;
  C << 1;
  CHECK_THROWS_WITH(hand_built(A, B, C).step_features(0, 0), Contains("does not settle"));
  A << 0.0;
  CHECK_THROWS_WITH(hand_built(A, B, C).steady_state_gain(), Contains("A is singular"));
}

TEST_CASE("RGA: rows and columns sum to one, scaling leaves it as it is, a tall G uses the pseudo-inverse",
          "[design]") {
  MatrixXd G(3, 3);
  G << 2.0, -1.0, 0.5, 0.3, 4.0, -2.0, -1.0, 0.2, 3.0;
  const MatrixXd L = relative_gain_array(G);
  for (int i = 0; i < 3; ++i) {
    CHECK(L.row(i).sum() == Approx(1.0));
    CHECK(L.col(i).sum() == Approx(1.0));
  }
  const MatrixXd S = Eigen::Vector3d(1e3, 1.0, 1e-2).asDiagonal() * G * Eigen::Vector3d(5.0, 0.1, 7.0).asDiagonal();
  CHECK((relative_gain_array(S) - L).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(condition_number(equilibrated(S)) == Approx(condition_number(equilibrated(G))).epsilon(0.5));

  MatrixXd T(3, 2);
  T << 1.0, 2.0, 0.5, -1.0, 3.0, 1.0;
  const MatrixXd LT = relative_gain_array(T);
  CHECK(LT.col(0).sum() == Approx(1.0));
  CHECK(LT.col(1).sum() == Approx(1.0));
}

TEST_CASE("a singular G(0) is refused by every interaction measure, a badly scaled one is not singular", "[design]") {
  MatrixXd G(2, 2);
  G << 1.0, 2.0, 2.0, 4.0;
  CHECK(gain_rank(G) == 1);
  CHECK_THROWS_AS(relative_gain_array(G), SingularGainError);
  CHECK_THROWS_WITH(condition_number(G), Contains("singular (rank 1 of 2)"));
  MatrixXd Z(2, 2);
  Z << 0.0, 0.0, 0.0, 0.092;
  CHECK(gain_rank(Z) == 1);
  CHECK_THROWS_AS(relative_gain_array(Z), SingularGainError);
  // Six orders of magnitude in each signal's units, yet two independent loops.
  MatrixXd W(2, 2);
  W << 1e4, 0.0, 0.0, 1e-4;
  CHECK(gain_rank(W) == 2);
  CHECK(relative_gain_array(W)(0, 0) == Approx(1.0));
  CHECK(condition_number(W) == Approx(1e8));
  CHECK(condition_number(equilibrated(W)) == Approx(1.0));
}

TEST_CASE("the Niederlinski index wants a square G and a one-to-one pairing of nonzero elements", "[design]") {
  MatrixXd G(2, 2);
  G << 1.0, 0.5, 0.0, 2.0;
  CHECK(niederlinski_index(G, {0, 1}) == Approx(1.0));
  CHECK_THROWS_AS(niederlinski_index(G, {0, 0}), std::invalid_argument);
  CHECK_THROWS_AS(niederlinski_index(G, {0}), std::invalid_argument);
  CHECK_THROWS_AS(niederlinski_index(G, {1, 0}), SingularGainError);  // g21 = 0
  CHECK_THROWS_AS(niederlinski_index(MatrixXd::Ones(2, 3), {0, 1}), std::invalid_argument);
}

TEST_CASE("the barn's linearisation: the analytic Jacobian and finite differences agree, the closed forms hold",
          "[design]") {
  // At u1 = 50 %, u2 = 0, 80 cows: Q = 0.5 + 14.5 * 0.5 = 7.75 m3/s,
  // tau_C = V / Q, tau_T = rho cp V / (rho cp Q + UA).
  const auto point = OperatingPoint::of_scenario(arcmas::test::scenario("mixed_4day"),
                                                 {{"u1", 50}, {"u2", 0}, {"n_cows", 80}});
  CHECK(point.solved());
  CHECK(point.residual() < 1e-12);
  const double Q = 7.75, rho_cp = 1.2 * 1005, tau_T = rho_cp * 3000 / (rho_cp * Q + 1500);
  CHECK(point.states()[0].value == Approx(420 + 1e6 * 80 * 5e-5 / Q));
  LinearisationOptions o;
  const LinearModel exact = linearise(point, o);
  o.finite_differences = true;
  const LinearModel fd = linearise(point, o);
  CHECK(exact.jacobian == JacobianSource::analytic);
  CHECK(fd.jacobian == JacobianSource::finite_differences);
  REQUIRE(exact.A.rows() == 4);  // C, T and the two lags
  CHECK((exact.A - fd.A).cwiseAbs().maxCoeff() < 1e-8 * exact.A.cwiseAbs().maxCoeff());
  CHECK((exact.B - fd.B).cwiseAbs().maxCoeff() < 1e-12);
  const MatrixXd G = exact.steady_state_gain();
  CHECK((G - fd.steady_state_gain()).cwiseAbs().maxCoeff() < 1e-6 * G.cwiseAbs().maxCoeff());
  CHECK(G(0, 0) == Approx(-(1e6 * 80 * 5e-5 / Q) / Q * 0.145));
  CHECK(G(1, 1) == Approx(1000.0 / (rho_cp * Q + 1500)));
  CHECK(exact.A(0, 0) == Approx(-Q / 3000));
  CHECK(exact.A(1, 1) == Approx(-1.0 / tau_T));
  CHECK(exact.A(2, 2) == Approx(-1.0 / 20));  // u1's 20 s lag
  // The lags have unit gain: G(0) is the same without them.
  o.lags = false;
  o.finite_differences = false;
  const LinearModel bare = linearise(point, o);
  CHECK(bare.A.rows() == 2);
  CHECK((bare.steady_state_gain() - G).cwiseAbs().maxCoeff() < 1e-12 * G.cwiseAbs().maxCoeff());
}

TEST_CASE("the quadruple tank: the zeros solve the plugin's closed form, the RGA its lambda11", "[design]") {
  struct Case {
    const char* scenario;
    double g1, g2;
  };
  for (const Case& c : {Case{"minphase", 0.70, 0.60}, Case{"nonminphase", 0.43, 0.34}}) {
    INFO(c.scenario);
    const auto point = OperatingPoint::of_scenario(arcmas::test::scenario(c.scenario, "quadtank"), {});
    LinearisationOptions o;
    o.outputs = {"h1", "h2"};
    const LinearModel m = linearise(point, o);
    const MatrixXd L = relative_gain_array(m.steady_state_gain());
    CHECK(L(0, 0) == Approx(c.g1 * c.g2 / (c.g1 + c.g2 - 1)).epsilon(1e-9));
    // (1 + z T3)(1 + z T4) = (1 - g1)(1 - g2) / (g1 g2), T_i = A_i / a_i sqrt(2 h_i / g).
    const double h3 = point.states()[2].value, h4 = point.states()[3].value;
    const double T3 = 28 / 0.071 * std::sqrt(2 * h3 / 981), T4 = 32 / 0.057 * std::sqrt(2 * h4 / 981);
    const double eta = (1 - c.g1) * (1 - c.g2) / (c.g1 * c.g2);
    const auto zeros = m.transmission_zeros();
    REQUIRE(zeros.size() == 2);
    for (const auto& z : zeros) {
      CHECK(std::fabs(z.imag()) < 1e-12);
      CHECK((1 + z.real() * T3) * (1 + z.real() * T4) == Approx(eta).epsilon(1e-6));
    }
    const bool nmp = c.g1 + c.g2 < 1;
    CHECK(right_half_plane(zeros[1], 0.05) == nmp);
    CHECK_FALSE(right_half_plane(zeros[0], 0.05));
    if (nmp) CHECK(std::fabs(zeros[1].real() - 0.013) <= 0.0013);  // the plugin's test: near +0.013 1/s
  }
}

TEST_CASE("an operating point refuses a held state, an unknown name and a value out of range", "[design]") {
  const auto barn = arcmas::test::scenario("mixed_4day");
  CHECK_THROWS_WITH(OperatingPoint::of_scenario(barn, {{"T", 5}}), Contains("'T' is a state of plant 'cowbarn'"));
  CHECK_THROWS_WITH(OperatingPoint::of_scenario(barn, {{"fan", 5}}), Contains("unknown name 'fan'"));
  CHECK_THROWS_WITH(OperatingPoint::of_scenario(barn, {{"u2", -1}}), Contains("outside the range of 'u2'"));
  CHECK_THROWS_AS(HeldValue::parse("u1=fast"), std::invalid_argument);
  CHECK(HeldValue::parse(" u1 = 50 ").value == 50.0);
}
