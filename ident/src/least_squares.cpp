#include "kiwi/ident/least_squares.hpp"

#include <cmath>
#include <limits>

namespace kiwi::ident {

LeastSquaresResult least_squares(const Eigen::MatrixXd& regressor, const Eigen::VectorXd& target) {
  LeastSquaresResult result;
  const Eigen::Index n = regressor.rows();
  const Eigen::Index p = regressor.cols();
  result.rows = n;
  Eigen::VectorXd scale = regressor.colwise().norm().transpose();
  for (Eigen::Index k = 0; k < p; ++k) {
    if (!(scale(k) > 0.0)) {
      scale(k) = 1.0;
    }
  }
  const Eigen::MatrixXd scaled = regressor * scale.cwiseInverse().asDiagonal();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(scaled);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(p).triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r);
  const double smallest = svd.singularValues()(p - 1);
  result.condition_number =
      smallest > 0.0 ? svd.singularValues()(0) / smallest : std::numeric_limits<double>::infinity();
  const Eigen::VectorXd theta_scaled = qr.solve(target);
  result.theta = theta_scaled.cwiseQuotient(scale);
  const Eigen::VectorXd residual = target - regressor * result.theta;
  const double dof = static_cast<double>(n > p ? n - p : 1);
  const double sigma2 = residual.squaredNorm() / dof;
  result.residual_rms = std::sqrt(residual.squaredNorm() / static_cast<double>(n > 0 ? n : 1));
  const Eigen::MatrixXd r_inv = r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd cov_scaled = sigma2 * r_inv * r_inv.transpose();
  result.covariance = scale.cwiseInverse().asDiagonal() * cov_scaled * scale.cwiseInverse().asDiagonal();
  return result;
}

}  // namespace kiwi::ident
