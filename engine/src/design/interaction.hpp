// How the loops of a multivariable plant interact, from its steady-state
// gain matrix G (rows: CVs, columns: MVs, each in its own unit):
//   RGA       Lambda = G .* (G^-1)^T (Bristol), pseudo-inverse for a
//             non-square G of full rank; scale-free, rows and columns sum to 1
//   NI        det G / prod_k G(cv_k, mv_k) for a one-to-one pairing
//             (Niederlinski): below zero, the closed loops with integral
//             action are unstable however they are tuned
//   cond      sigma_max / sigma_min: in the signals' units, so it depends on
//             them; also after each row and column is scaled to a largest
//             entry of 1, which it does not
// G is singular when its scaled form has a singular value below 1e-9 of
// the largest: none of these is then defined, and the functions say so.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

namespace arcmas::design {

/** A gain matrix the analysis cannot use (singular, or not finite). */
class SingularGainError : public std::domain_error {
 public:
  using std::domain_error::domain_error;
};

/** G with each row, then each column, divided by its largest |entry| (a
 *  zero row or column stays zero). */
Eigen::MatrixXd equilibrated(const Eigen::MatrixXd& G);

/** The rank of G, judged on equilibrated(G). */
Eigen::Index gain_rank(const Eigen::MatrixXd& G);

/** Lambda = G .* (G^-1)^T (G^+ for a non-square G). SingularGainError when
 *  G is not of full rank or not finite. */
Eigen::MatrixXd relative_gain_array(const Eigen::MatrixXd& G);

/** sigma_max / sigma_min of G; SingularGainError as relative_gain_array. */
double condition_number(const Eigen::MatrixXd& G);

/** The Niederlinski index of the pairing in which CV k (row k) is paired
 *  with MV mv_of_cv[k] (a column). std::invalid_argument unless G is square
 *  and the pairing one-to-one; SingularGainError where a paired element is
 *  zero. */
double niederlinski_index(const Eigen::MatrixXd& G, const std::vector<std::size_t>& mv_of_cv);

}  // namespace arcmas::design
