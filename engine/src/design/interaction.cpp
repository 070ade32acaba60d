#include "design/interaction.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace arcmas::design {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

constexpr double kRankTolerance = 1e-9;

void require_full_rank(const MatrixXd& G, const char* what) {
  if (G.size() == 0) throw SingularGainError(fmt::format("{}: the gain matrix is empty", what));
  if (!G.allFinite()) throw SingularGainError(fmt::format("{}: the gain matrix is not finite", what));
  const Index rank = gain_rank(G);
  if (rank < std::min(G.rows(), G.cols()))
    throw SingularGainError(fmt::format("{}: G(0) is singular (rank {} of {})", what, rank,
                                        std::min(G.rows(), G.cols())));
}

}  // namespace

MatrixXd equilibrated(const MatrixXd& G) {
  MatrixXd S = G;
  for (Index r = 0; r < S.rows(); ++r) {
    const double top = S.row(r).cwiseAbs().maxCoeff();
    if (top > 0) S.row(r) /= top;
  }
  for (Index c = 0; c < S.cols(); ++c) {
    const double top = S.col(c).cwiseAbs().maxCoeff();
    if (top > 0) S.col(c) /= top;
  }
  return S;
}

Index gain_rank(const MatrixXd& G) {
  if (G.size() == 0) return 0;
  const Eigen::JacobiSVD<MatrixXd> svd(equilibrated(G));
  const auto& s = svd.singularValues();
  if (!(s(0) > 0)) return 0;
  Index rank = 0;
  for (Index i = 0; i < s.size(); ++i)
    if (s(i) > kRankTolerance * s(0)) ++rank;
  return rank;
}

MatrixXd relative_gain_array(const MatrixXd& G) {
  require_full_rank(G, "RGA");
  if (G.rows() == G.cols()) return G.cwiseProduct(G.inverse().transpose());
  return G.cwiseProduct(G.completeOrthogonalDecomposition().pseudoInverse().transpose());
}

double condition_number(const MatrixXd& G) {
  require_full_rank(G, "condition number");
  const Eigen::JacobiSVD<MatrixXd> svd(G);
  const auto& s = svd.singularValues();
  return s(0) / s(s.size() - 1);
}

double niederlinski_index(const MatrixXd& G, const std::vector<std::size_t>& mv_of_cv) {
  const Index n = G.rows();
  if (G.cols() != n)
    throw std::invalid_argument(
        fmt::format("Niederlinski index: G(0) must be square, it is {} x {}", G.rows(), G.cols()));
  if (static_cast<Index>(mv_of_cv.size()) != n)
    throw std::invalid_argument(
        fmt::format("Niederlinski index: the pairing must give an MV to each of the {} CVs", n));
  std::vector<char> used(static_cast<std::size_t>(n), 0);
  for (std::size_t mv : mv_of_cv) {
    if (static_cast<Index>(mv) >= n || used[mv])
      throw std::invalid_argument("Niederlinski index: the pairing must use each MV once");
    used[mv] = 1;
  }
  // Columns reordered so that each CV's MV sits on the diagonal.
  MatrixXd P(n, n);
  double diagonal = 1.0;
  for (Index k = 0; k < n; ++k) {
    P.col(k) = G.col(static_cast<Index>(mv_of_cv[static_cast<std::size_t>(k)]));
    diagonal *= P(k, k);
  }
  if (!(diagonal != 0.0) || !std::isfinite(diagonal))
    throw SingularGainError("Niederlinski index: a paired element of G(0) is zero: that MV does not move its CV");
  return P.determinant() / diagonal;
}

}  // namespace arcmas::design
