// Zero-phase Gaussian smoothing of sampled signals and its exact derivatives
// (the state-variable-filter idea, offline): every term of a linear ODE passed
// through the same filter keeps the equation, so derivatives come from the
// smooth kernel instead of differencing quantised angles.
#pragma once

#include <cstddef>
#include <vector>

namespace kiwi::ident::signals {

struct Kernel {
  double sigma_samples = 0.0;
  std::ptrdiff_t half_width = 0;
};

Kernel make_kernel(double sigma_samples);

// Filtered value (order 0), first (1) or second (2) time derivative of the
// smoothed signal at fractional sample position `at`, period_s per sample.
double filter_at(const std::vector<double>& x, const Kernel& kernel, double at, int order, double period_s);

// Running sum: angle after each sample (counts) from per-tick increments.
std::vector<double> cumulative(const std::vector<double>& increments);

}  // namespace kiwi::ident::signals
