// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "kiwi/ident/least_squares.hpp"

TEST_GROUP(LeastSquares){};

TEST(LeastSquares, RecoversAnExactLine) {
  Eigen::MatrixXd x(50, 2);
  Eigen::VectorXd y(50);
  for (int k = 0; k < 50; ++k) {
    x(k, 0) = k * 1e-3;  // columns of very different scale
    x(k, 1) = 1e3;
    y(k) = 2.5 * x(k, 0) - 0.75 * x(k, 1);
  }
  const auto fit = kiwi::ident::least_squares(x, y);
  DOUBLES_EQUAL(2.5, fit.theta(0), 1e-9);
  DOUBLES_EQUAL(-0.75, fit.theta(1), 1e-12);
  CHECK(fit.condition_number < 10.0);  // column scaling keeps units out of it
}

TEST(LeastSquares, StandardErrorOfAMeanIsSigmaOverRootN) {
  // Alternating ±1 around 3: residual σ̂ = sqrt(n/(n-1)), se = σ̂/√n.
  const int n = 100;
  Eigen::MatrixXd x = Eigen::MatrixXd::Ones(n, 1);
  Eigen::VectorXd y(n);
  for (int k = 0; k < n; ++k) {
    y(k) = 3.0 + (k % 2 == 0 ? 1.0 : -1.0);
  }
  const auto fit = kiwi::ident::least_squares(x, y);
  DOUBLES_EQUAL(3.0, fit.theta(0), 1e-12);
  DOUBLES_EQUAL(std::sqrt(100.0 / 99.0) / 10.0, fit.standard_error(0), 1e-12);
}

TEST(LeastSquares, CollinearColumnsShowInTheConditionNumber) {
  Eigen::MatrixXd x(20, 2);
  Eigen::VectorXd y(20);
  for (int k = 0; k < 20; ++k) {
    x(k, 0) = k;
    x(k, 1) = 2.0 * k + 1e-9 * (k % 3);
    y(k) = k;
  }
  CHECK(kiwi::ident::least_squares(x, y).condition_number > 1e6);
}
