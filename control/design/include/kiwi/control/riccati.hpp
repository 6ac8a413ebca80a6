// Discrete algebraic Riccati equation, solved on the host in double.
//
//   X = Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q
//
// by the structured doubling algorithm (Chu, Fan, Lin 2005): with G = B R⁻¹ Bᵀ,
//   A' = A (I + G H)⁻¹ A,  G' = G + A (I + G H)⁻¹ G Aᵀ,  H' = H + Aᵀ H (I + G H)⁻¹ A,
// H → X quadratically. Unlike fixed-point iteration it does not stall when the
// closed loop has slow modes (integrators, wheel angles), and unlike the
// Hamiltonian Schur method it never forms the badly scaled symplectic pencil.
// The drive's solutions have cond ≈ 1e11, so the result is always reported with
// its relative residual; callers reject a solution whose residual is too large.
//
// The solver works on dynamic-size matrices in its own translation unit
// (control/design/src/riccati.cpp): the decompositions it needs are compiled once
// instead of once per problem size, which took minutes of build time per
// including file. The fixed-size wrappers below only copy.
#pragma once

#include <Eigen/Core>

namespace kiwi::control {

struct RiccatiReport {
  bool converged = false;
  int iterations = 0;
  double relative_residual = 0.0;  // ‖X − ric(X)‖_F / ‖X‖_F
  double condition_number = 0.0;   // 1-norm condition estimate of X (from its Cholesky factor)
};

struct DynamicRiccatiSolution {
  Eigen::MatrixXd x;
  Eigen::MatrixXd gain;  // (R + Bᵀ X B)⁻¹ Bᵀ X A: u = −gain·x is optimal
  RiccatiReport report;
};

DynamicRiccatiSolution solve_dare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                  const Eigen::MatrixXd& q, const Eigen::MatrixXd& r,
                                  int max_iterations = 100);

// Steady-state current-estimator gain of the Kalman filter for
// x⁺ = A x + w, y = C x + v (cov w = Q, cov v = R): L = P⁻Cᵀ(C P⁻ Cᵀ + R)⁻¹,
// P⁻ the a-priori DARE solution (the dual problem Aᵀ, Cᵀ).
Eigen::MatrixXd kalman_current_estimator_gain(const Eigen::MatrixXd& a, const Eigen::MatrixXd& c,
                                              const Eigen::MatrixXd& q, const Eigen::MatrixXd& r,
                                              RiccatiReport* report);

template <int N, int M>
struct RiccatiSolution {
  Eigen::Matrix<double, N, N> x;
  Eigen::Matrix<double, M, N> gain;
  RiccatiReport report;
};

template <int N, int M>
RiccatiSolution<N, M> solve_dare(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, M>& b,
                                 const Eigen::Matrix<double, N, N>& q, const Eigen::Matrix<double, M, M>& r,
                                 int max_iterations = 100) {
  const DynamicRiccatiSolution dynamic = solve_dare(Eigen::MatrixXd(a), Eigen::MatrixXd(b),
                                                    Eigen::MatrixXd(q), Eigen::MatrixXd(r), max_iterations);
  return {dynamic.x, dynamic.gain, dynamic.report};
}

}  // namespace kiwi::control
