#include "kiwi/control/riccati.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace kiwi::control {

using Eigen::MatrixXd;

namespace {

// Right-hand side of the DARE, for the residual.
MatrixXd riccati_map(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r,
                     const MatrixXd& x) {
  const MatrixXd s = r + b.transpose() * x * b;
  const MatrixXd bxa = b.transpose() * x * a;
  return a.transpose() * x * a - bxa.transpose() * s.llt().solve(bxa) + q;
}

}  // namespace

DynamicRiccatiSolution solve_dare(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r,
                                  int max_iterations) {
  const Eigen::Index n = a.rows();
  const MatrixXd identity = MatrixXd::Identity(n, n);
  MatrixXd ak = a;
  MatrixXd gk = b * r.llt().solve(b.transpose());
  MatrixXd hk = q;
  DynamicRiccatiSolution out;
  for (int k = 0; k < max_iterations; ++k) {
    const Eigen::PartialPivLU<MatrixXd> lu(identity + gk * hk);
    const MatrixXd w_a = lu.solve(ak);  // (I + G H)⁻¹ A
    const MatrixXd w_g = lu.solve(gk);  // (I + G H)⁻¹ G
    const MatrixXd h_next = hk + ak.transpose() * hk * w_a;
    const MatrixXd g_next = gk + ak * w_g * ak.transpose();
    ak = ak * w_a;
    const double change = (h_next - hk).norm();
    hk = 0.5 * (h_next + h_next.transpose());  // keep symmetry against round-off
    gk = 0.5 * (g_next + g_next.transpose());
    out.report.iterations = k + 1;
    if (change <= 1e-15 * hk.norm()) {
      out.report.converged = true;
      break;
    }
  }
  out.x = hk;
  const MatrixXd s = r + b.transpose() * hk * b;
  out.gain = s.llt().solve(b.transpose() * hk * a);
  out.report.relative_residual = (hk - riccati_map(a, b, q, r, hk)).norm() / hk.norm();
  // X is symmetric positive definite: the Cholesky factor's reciprocal
  // condition estimate (LAPACK's xPOCON) is cheap, where an eigensolver would
  // double this file's compile time for one diagnostic figure.
  const Eigen::LLT<MatrixXd> cholesky(hk);
  out.report.condition_number =
      cholesky.info() == Eigen::Success && cholesky.rcond() > 0.0 ? 1.0 / cholesky.rcond() : HUGE_VAL;
  return out;
}

MatrixXd kalman_current_estimator_gain(const MatrixXd& a, const MatrixXd& c, const MatrixXd& q,
                                       const MatrixXd& r, RiccatiReport* report) {
  const DynamicRiccatiSolution solution = solve_dare(a.transpose(), c.transpose(), q, r);
  if (report != nullptr) {
    *report = solution.report;
  }
  const MatrixXd s = c * solution.x * c.transpose() + r;
  return s.llt().solve(c * solution.x).transpose();
}

}  // namespace kiwi::control
