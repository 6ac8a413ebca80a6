#include "signals.hpp"

#include <cmath>

namespace kiwi::ident::signals {

Kernel make_kernel(double sigma_samples) {
  Kernel k;
  k.sigma_samples = sigma_samples;
  k.half_width = static_cast<std::ptrdiff_t>(std::ceil(4.0 * sigma_samples));
  return k;
}

double filter_at(const std::vector<double>& x, const Kernel& kernel, double at, int order, double period_s) {
  const auto n = static_cast<std::ptrdiff_t>(x.size());
  // Taps symmetric about `at` (an integer or a half-integer position), so odd
  // moments of even kernels vanish exactly.
  const auto first =
      static_cast<std::ptrdiff_t>(std::ceil(at - static_cast<double>(kernel.half_width) - 0.5));
  const auto last =
      static_cast<std::ptrdiff_t>(std::floor(at + static_cast<double>(kernel.half_width) + 0.5));
  const double s2 = kernel.sigma_samples * kernel.sigma_samples;
  const auto sample = [&](std::ptrdiff_t j) {
    return x[static_cast<std::size_t>(j < 0 ? 0 : (j >= n ? n - 1 : j))];
  };
  // The signal relative to its value near `at`: a derivative kernel whose
  // weights do not sum to exactly zero must not see the absolute level
  // (an angle of hundreds of radians).
  const double reference = order == 0 ? 0.0 : sample(static_cast<std::ptrdiff_t>(std::floor(at)));
  double g_sum = 0.0;
  double value = 0.0;
  double norm = 0.0;
  double g_weighted = 0.0;
  for (std::ptrdiff_t j = first; j <= last; ++j) {
    const double t = static_cast<double>(j) - at;  // sample position relative to `at`
    const double g = std::exp(-0.5 * t * t / s2);
    const double xj = sample(j) - reference;
    g_sum += g;
    if (order == 0) {
      value += g * xj;
    } else if (order == 1) {
      value += g * t * xj;  // ∝ derivative of the Gaussian
      norm += g * t * t;    // makes a unit ramp read exactly 1
    } else {
      value += g * (t * t - s2) * xj;
      norm += g * (t * t - s2) * t * t * 0.5;  // a unit parabola t²/2 reads exactly 1 ...
      g_weighted += g * xj;
    }
  }
  if (order == 0) {
    return value / g_sum;
  }
  if (order == 1) {
    return value / norm / period_s;
  }
  // ... once the kernel's weights sum to zero: remove their mean (as a multiple of g).
  double w_sum = 0.0;
  double w_t2 = 0.0;
  for (std::ptrdiff_t j = first; j <= last; ++j) {
    const double t = static_cast<double>(j) - at;
    const double g = std::exp(-0.5 * t * t / s2);
    w_sum += g * (t * t - s2);
    w_t2 += g * t * t * 0.5;
  }
  const double alpha = w_sum / g_sum;
  return (value - alpha * g_weighted) / (norm - alpha * w_t2) / (period_s * period_s);
}

std::vector<double> cumulative(const std::vector<double>& increments) {
  std::vector<double> out(increments.size());
  double total = 0.0;
  for (std::size_t k = 0; k < increments.size(); ++k) {
    total += increments[k];
    out[k] = total;
  }
  return out;
}

}  // namespace kiwi::ident::signals
