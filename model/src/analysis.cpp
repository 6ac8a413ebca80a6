#include "kiwi/model/analysis.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "kiwi/model/constants.hpp"
#include "kiwi/model/drivetrain.hpp"

namespace kiwi::model {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

double frobenius(const Eigen::MatrixXd& m) {
  return m.size() == 0 ? 0.0 : m.norm();
}

// Tolerance for "numerically zero" relative to the size of A.
double axis_tolerance(const Eigen::MatrixXd& a) {
  return 1e-10 * std::max(1.0, frobenius(a));
}

void check_pair(const DynamicSystem& sys, int output, int input) {
  if (output < 0 || output >= sys.c.rows() || input < 0 || input >= sys.b.cols()) {
    throw std::out_of_range("input or output index out of range");
  }
}

}  // namespace

StaircaseResult controllability_staircase(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::Index n = a.rows();
  const double tol = static_cast<double>(n * n) * kEps * std::max({frobenius(a), frobenius(b), 1e-300});
  StaircaseResult result;
  Eigen::MatrixXd ak = a;
  Eigen::MatrixXd bk = b;
  Eigen::Index remaining = n;
  while (remaining > 0 && bk.cols() > 0) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(bk, Eigen::ComputeFullU);
    const Eigen::VectorXd& sigma = svd.singularValues();
    int rank = 0;
    for (Eigen::Index i = 0; i < sigma.size(); ++i) {
      rank += sigma(i) > tol ? 1 : 0;
    }
    if (rank == 0) {
      break;
    }
    result.block_sizes.push_back(rank);
    result.controllable_dimension += rank;
    if (rank >= remaining) {
      break;
    }
    // Rotate so the first `rank` coordinates span range(B_k); the coupling of
    // the rest to them is the next step's input matrix.
    const Eigen::MatrixXd& u = svd.matrixU();
    const Eigen::MatrixXd rotated = u.transpose() * ak * u;
    const Eigen::Index rest = remaining - rank;
    bk = rotated.bottomLeftCorner(rest, rank);
    ak = rotated.bottomRightCorner(rest, rest);
    remaining = rest;
  }
  return result;
}

double pbh_controllability_margin(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::Index n = a.rows();
  const double scale = std::max({frobenius(a), frobenius(b), 1e-300});
  double margin = std::numeric_limits<double>::infinity();
  for (const Complex& lambda : poles(a)) {
    Eigen::MatrixXcd pencil(n, n + b.cols());
    pencil.leftCols(n) = a.cast<Complex>() - lambda * Eigen::MatrixXcd::Identity(n, n);
    pencil.rightCols(b.cols()) = b.cast<Complex>();
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(pencil);
    margin = std::min(margin, svd.singularValues()(n - 1) / scale);
  }
  return margin;
}

bool is_controllable(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return controllability_staircase(a, b).controllable_dimension == a.rows();
}

bool is_observable(const Eigen::MatrixXd& a, const Eigen::MatrixXd& c) {
  return is_controllable(a.transpose(), c.transpose());
}

std::string to_string(Stability stability) {
  switch (stability) {
    case Stability::asymptotically_stable:
      return "asymptotically stable";
    case Stability::marginally_stable:
      return "marginally stable";
    case Stability::unstable:
      return "unstable";
  }
  return "unknown";
}

std::vector<Complex> poles(const Eigen::MatrixXd& a) {
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(a, false);
  std::vector<Complex> result(solver.eigenvalues().data(), solver.eigenvalues().data() + a.rows());
  std::sort(result.begin(), result.end(), [](const Complex& x, const Complex& y) {
    return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
  });
  return result;
}

Stability stability(const Eigen::MatrixXd& a) {
  const double tol = axis_tolerance(a);
  const auto all = poles(a);
  std::vector<Complex> on_axis;
  for (const auto& p : all) {
    if (p.real() > tol) {
      return Stability::unstable;
    }
    if (p.real() >= -tol) {
      on_axis.push_back(p);
    }
  }
  if (on_axis.empty()) {
    return Stability::asymptotically_stable;
  }
  // Marginal only if every pole on the axis is non-defective (no Jordan block):
  // geometric multiplicity n − rank(A − λI) equals the algebraic one.
  const Eigen::Index n = a.rows();
  for (const auto& p : on_axis) {
    int algebraic = 0;
    for (const auto& q : on_axis) {
      algebraic += std::abs(p - q) <= 1e3 * tol ? 1 : 0;
    }
    const Eigen::MatrixXcd shifted = a.cast<Complex>() - p * Eigen::MatrixXcd::Identity(n, n);
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(shifted);
    int rank = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      rank += svd.singularValues()(i) > 1e3 * tol ? 1 : 0;
    }
    if (n - rank < algebraic) {
      return Stability::unstable;
    }
  }
  return Stability::marginally_stable;
}

std::vector<double> time_constants_s(const Eigen::MatrixXd& a) {
  const double tol = axis_tolerance(a);
  std::vector<double> result;
  for (const auto& p : poles(a)) {
    if (p.real() < -tol) {
      result.push_back(-1.0 / p.real());
    }
  }
  std::sort(result.begin(), result.end());
  return result;
}

int integrator_count(const Eigen::MatrixXd& a) {
  const double tol = axis_tolerance(a);
  int count = 0;
  for (const auto& p : poles(a)) {
    count += std::abs(p) <= tol ? 1 : 0;
  }
  return count;
}

std::vector<double> polynomial_from_roots(const std::vector<Complex>& roots, double leading) {
  std::vector<Complex> coefficients{Complex(leading, 0.0)};
  for (const auto& root : roots) {
    std::vector<Complex> next(coefficients.size() + 1, Complex(0.0, 0.0));
    for (std::size_t i = 0; i < coefficients.size(); ++i) {
      next[i] += coefficients[i];
      next[i + 1] -= coefficients[i] * root;
    }
    coefficients = next;
  }
  std::vector<double> result;
  result.reserve(coefficients.size());
  for (const auto& c : coefficients) {
    result.push_back(c.real());
  }
  return result;
}

namespace {

// Finite generalised eigenvalues of ([A B; C D], [I 0; 0 0]), `count` of them
// (the ones furthest from infinity).
std::vector<Complex> pencil_zeros(const DynamicSystem& sys, Eigen::Index count) {
  const Eigen::Index n = sys.a.rows();
  const Eigen::Index m = sys.b.cols();
  const Eigen::Index p = sys.c.rows();
  Eigen::MatrixXd lhs(n + p, n + m);
  lhs << sys.a, sys.b, sys.c, sys.d;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + p, n + m);
  rhs.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> solver(lhs, rhs, false);
  std::vector<std::pair<double, Complex>> candidates;  // (|beta|/|alpha|, value)
  for (Eigen::Index i = 0; i < solver.alphas().size(); ++i) {
    const Complex alpha = solver.alphas()(i);
    const double beta = solver.betas()(i);
    const double finiteness = std::abs(beta) / std::max(std::abs(alpha), 1e-300);
    candidates.emplace_back(finiteness, beta != 0.0 ? alpha / beta : Complex(0.0, 0.0));
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<Complex> zeros;
  for (Eigen::Index i = 0; i < count && i < static_cast<Eigen::Index>(candidates.size()); ++i) {
    zeros.push_back(candidates[static_cast<std::size_t>(i)].second);
  }
  std::sort(zeros.begin(), zeros.end(), [](const Complex& x, const Complex& y) {
    return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
  });
  return zeros;
}

}  // namespace

ZeroPoleGain zero_pole_gain(const DynamicSystem& sys, int output, int input) {
  check_pair(sys, output, input);
  const Eigen::Index n = sys.a.rows();
  const Eigen::RowVectorXd c = sys.c.row(output);
  const Eigen::VectorXd b = sys.b.col(input);
  const double d = sys.d(output, input);
  ZeroPoleGain zpk;
  zpk.poles = poles(sys.a);
  // Relative degree from the Markov parameters d, cb, cAb, …; a product that
  // is zero up to rounding (|c·v| ≤ 1e-11 ‖c‖‖v‖) counts as zero.
  Eigen::Index relative_degree = -1;
  if (std::abs(d) > 0.0) {
    relative_degree = 0;
    zpk.gain = d;
  } else {
    Eigen::VectorXd v = b;
    for (Eigen::Index k = 1; k <= n; ++k) {
      const double markov = c.dot(v);
      if (std::abs(markov) > 1e-11 * c.norm() * v.norm()) {
        relative_degree = k;
        zpk.gain = markov;
        break;
      }
      v = sys.a * v;
    }
  }
  if (relative_degree < 0) {
    return zpk;  // G ≡ 0
  }
  DynamicSystem siso{sys.a, b, c, Eigen::MatrixXd::Constant(1, 1, d)};
  zpk.zeros = pencil_zeros(siso, n - relative_degree);
  return zpk;
}

std::vector<Complex> invariant_zeros(const DynamicSystem& sys) {
  if (sys.b.cols() != sys.c.rows()) {
    throw std::invalid_argument("invariant zeros need a square system");
  }
  // The pencil has n + m eigenvalues, at most n finite; keep those whose
  // β/α is not rounding noise.
  const Eigen::Index n = sys.a.rows();
  const Eigen::Index m = sys.b.cols();
  Eigen::MatrixXd lhs(n + m, n + m);
  lhs << sys.a, sys.b, sys.c, sys.d;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + m, n + m);
  rhs.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> solver(lhs, rhs, false);
  std::vector<Complex> zeros;
  const double scale = std::max(1.0, lhs.norm());
  for (Eigen::Index i = 0; i < solver.alphas().size(); ++i) {
    const Complex alpha = solver.alphas()(i);
    const double beta = solver.betas()(i);
    // |z| beyond 1e3·‖pencil‖ is an infinite eigenvalue blurred by rounding.
    if (std::abs(beta) > 1e-9 * std::max(std::abs(alpha), 1.0) && std::abs(alpha / beta) < 1e3 * scale) {
      zeros.push_back(alpha / beta);
    }
  }
  std::sort(zeros.begin(), zeros.end(), [](const Complex& x, const Complex& y) {
    return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
  });
  return zeros;
}

TransferFunction transfer_function(const DynamicSystem& sys, int output, int input) {
  const ZeroPoleGain zpk = zero_pole_gain(sys, output, input);
  TransferFunction tf;
  tf.denominator = polynomial_from_roots(zpk.poles, 1.0);
  tf.numerator = zpk.gain == 0.0 ? std::vector<double>{0.0} : polynomial_from_roots(zpk.zeros, zpk.gain);
  return tf;
}

Eigen::MatrixXd dc_gain(const DynamicSystem& sys) {
  const Eigen::Index n = sys.a.rows();
  std::vector<Eigen::Index> integrators;
  std::vector<Eigen::Index> rest;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (sys.a.col(j).cwiseAbs().maxCoeff() == 0.0) {
      integrators.push_back(j);
    } else {
      rest.push_back(j);
    }
  }
  const auto r = static_cast<Eigen::Index>(rest.size());
  Eigen::MatrixXd a_r(r, r);
  Eigen::MatrixXd b_r(r, sys.b.cols());
  for (Eigen::Index i = 0; i < r; ++i) {
    b_r.row(i) = sys.b.row(rest[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < r; ++j) {
      a_r(i, j) = sys.a(rest[static_cast<std::size_t>(i)], rest[static_cast<std::size_t>(j)]);
    }
  }
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd gain = Eigen::MatrixXd::Constant(sys.c.rows(), sys.b.cols(), inf);
  // An empty block (every state a free integrator) needs no solve.
  const Eigen::MatrixXd a_solvable = r > 0 ? a_r : Eigen::MatrixXd::Identity(1, 1);
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(a_solvable);
  if (!lu.isInvertible()) {
    return gain;  // a hidden integrator among the coupled states
  }
  // Steady state of the coupled states, and the rates of the free integrators.
  const Eigen::MatrixXd x_r = r > 0 ? Eigen::MatrixXd(-lu.solve(b_r)) : Eigen::MatrixXd(0, sys.b.cols());
  for (Eigen::Index k = 0; k < sys.b.cols(); ++k) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    for (Eigen::Index i = 0; i < r; ++i) {
      x(rest[static_cast<std::size_t>(i)]) = x_r(i, k);
    }
    const Eigen::VectorXd rate = sys.a * x + sys.b.col(k);
    // An integrator whose steady rate is zero settles at z = A_ir ∫(x_r − x_ss) dt
    // = A_ir A_r⁻¹ x_ss (the transient's area), from x(0) = 0.
    const Eigen::VectorXd area = r > 0 ? Eigen::VectorXd(lu.solve(x_r.col(k))) : Eigen::VectorXd(0);
    std::vector<bool> drifts(static_cast<std::size_t>(n), false);
    for (const auto j : integrators) {
      drifts[static_cast<std::size_t>(j)] = std::abs(rate(j)) > 1e-12 * (1.0 + x.norm());
      double settled = 0.0;
      for (Eigen::Index i = 0; i < r; ++i) {
        settled += sys.a(j, rest[static_cast<std::size_t>(i)]) * area(i);
      }
      x(j) = settled;
    }
    for (Eigen::Index out = 0; out < sys.c.rows(); ++out) {
      bool unbounded = false;
      for (const auto j : integrators) {
        unbounded = unbounded || (sys.c(out, j) != 0.0 && drifts[static_cast<std::size_t>(j)]);
      }
      gain(out, k) = unbounded ? inf : sys.c.row(out).dot(x) + sys.d(out, k);
    }
  }
  return gain;
}

TimeResponse time_response(const DynamicSystem& sys, int input, Excitation excitation, double t_end_s,
                           double dt_s) {
  if (input < 0 || input >= sys.b.cols()) {
    throw std::out_of_range("input index out of range");
  }
  if (!(dt_s > 0.0) || !(t_end_s >= 0.0)) {
    throw std::invalid_argument("need dt > 0 and t_end >= 0");
  }
  const auto discrete = discretize(sys, dt_s, DiscretizationMethod::zoh);
  const auto samples = static_cast<Eigen::Index>(std::floor(t_end_s / dt_s + 1e-9)) + 1;
  TimeResponse response;
  response.states.resize(samples, sys.a.rows());
  response.outputs.resize(samples, sys.c.rows());
  Eigen::VectorXd x = excitation == Excitation::impulse ? Eigen::VectorXd(sys.b.col(input))
                                                        : Eigen::VectorXd::Zero(sys.a.rows());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(sys.b.cols());
  if (excitation == Excitation::step) {
    u(input) = 1.0;
  }
  for (Eigen::Index k = 0; k < samples; ++k) {
    response.time_s.push_back(static_cast<double>(k) * dt_s);
    response.states.row(k) = x.transpose();
    // The impulse's D·δ(t) term is not a sample value and is left out.
    response.outputs.row(k) = (sys.c * x + sys.d * u).transpose();
    x = discrete.ad * x + discrete.bd * u;
  }
  return response;
}

Eigen::MatrixXcd frequency_response(const DynamicSystem& sys, double omega_rad_s) {
  const Eigen::Index n = sys.a.rows();
  const Eigen::MatrixXcd resolvent =
      Complex(0.0, omega_rad_s) * Eigen::MatrixXcd::Identity(n, n) - sys.a.cast<Complex>();
  const Eigen::MatrixXcd x = resolvent.partialPivLu().solve(sys.b.cast<Complex>());
  return sys.c.cast<Complex>() * x + sys.d.cast<Complex>();
}

FrequencyResponse frequency_response(const DynamicSystem& sys, int output, int input, double omega_min_rad_s,
                                     double omega_max_rad_s, int points) {
  check_pair(sys, output, input);
  if (!(omega_min_rad_s > 0.0) || !(omega_max_rad_s > omega_min_rad_s) || points < 2) {
    throw std::invalid_argument("need 0 < omega_min < omega_max and at least 2 points");
  }
  FrequencyResponse response;
  const double log_min = std::log10(omega_min_rad_s);
  const double step = (std::log10(omega_max_rad_s) - log_min) / static_cast<double>(points - 1);
  double previous_phase = 0.0;
  for (int k = 0; k < points; ++k) {
    const double omega = std::pow(10.0, log_min + step * static_cast<double>(k));
    const Complex g = frequency_response(sys, omega)(output, input);
    double phase = std::arg(g) * 180.0 / kPi;
    if (k > 0) {
      phase += 360.0 * std::round((previous_phase - phase) / 360.0);  // unwrap
    }
    previous_phase = phase;
    response.omega_rad_s.push_back(omega);
    response.value.push_back(g);
    response.magnitude_db.push_back(20.0 * std::log10(std::abs(g)));
    response.phase_deg.push_back(phase);
  }
  return response;
}

DynamicSystem with_outputs(const DynamicSystem& sys, const std::vector<int>& output_rows) {
  DynamicSystem out{sys.a, sys.b,
                    Eigen::MatrixXd(static_cast<Eigen::Index>(output_rows.size()), sys.a.cols()),
                    Eigen::MatrixXd(static_cast<Eigen::Index>(output_rows.size()), sys.b.cols())};
  for (std::size_t i = 0; i < output_rows.size(); ++i) {
    out.c.row(static_cast<Eigen::Index>(i)) = sys.c.row(output_rows[i]);
    out.d.row(static_cast<Eigen::Index>(i)) = sys.d.row(output_rows[i]);
  }
  return out;
}

std::vector<int> encoder_outputs() {
  return {kAngleIndex, kAngleIndex + 1, kAngleIndex + 2};
}

std::vector<int> encoder_and_current_outputs() {
  return {kAngleIndex, kAngleIndex + 1, kAngleIndex + 2, kCurrentIndex, kCurrentIndex + 1, kCurrentIndex + 2};
}

const std::vector<std::string>& state_names() {
  static const std::vector<std::string> names{"phi_n1",  "phi_n2", "phi_n3", "dphi_n1", "dphi_n2",
                                              "dphi_n3", "i1",     "i2",     "i3"};
  return names;
}

const std::vector<std::string>& output_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> all = state_names();
    all.insert(all.end(), {"xi_dot", "eta_dot", "omega"});
    return all;
  }();
  return names;
}

const std::vector<std::string>& output_units() {
  static const std::vector<std::string> units{"rad", "rad", "rad", "rad/s", "rad/s", "rad/s",
                                              "A",   "A",   "A",   "m/s",   "m/s",   "rad/s"};
  return units;
}

}  // namespace kiwi::model
