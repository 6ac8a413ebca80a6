// Ordinary least squares with the figures a refusal needs: parameter
// covariance (σ̂²(XᵀX)⁻¹, σ̂² from the residual) and the condition number of
// the column-normalised regressor, so units do not inflate it.
#pragma once

#include <Eigen/Dense>

namespace kiwi::ident {

struct LeastSquaresResult {
  Eigen::VectorXd theta;
  Eigen::MatrixXd covariance;
  double condition_number = 0.0;
  double residual_rms = 0.0;
  Eigen::Index rows = 0;

  [[nodiscard]] double standard_error(Eigen::Index k) const { return std::sqrt(covariance(k, k)); }
};

LeastSquaresResult least_squares(const Eigen::MatrixXd& regressor, const Eigen::VectorXd& target);

}  // namespace kiwi::ident
