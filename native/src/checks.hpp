// orientkit — input checks shared by the batch loops (internal header).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "orientkit/batch.hpp"

namespace orientkit::detail {

inline bool all_finite(const double* p, std::size_t width) {
  for (std::size_t k = 0; k < width; ++k) {
    if (!std::isfinite(p[k])) return false;
  }
  return true;
}

inline void require_finite(const char* argument, const double* p, std::size_t width,
                           std::size_t i) {
  if (!all_finite(p + i * width, width)) throw InputError(argument, i, "non-finite value");
}

/// A finite, non-zero quaternion argument, normalized. The squared norm may underflow for
/// denormal inputs, so the test is on the largest component.
inline Quat<double> checked_unit_quat(const char* argument, const double* q, std::size_t i) {
  require_finite(argument, q, 4, i);
  const Eigen::Map<const Quat<double>> m(q + 4 * i);
  const double scale = m.cwiseAbs().maxCoeff();
  if (scale == 0.0) throw InputError(argument, i, "zero quaternion");
  return orientkit::quat_normalize<double>(m / scale);
}

/// A non-zero quaternion for functions that need its magnitude (inverse).
inline Quat<double> checked_quat(const char* argument, const double* q, std::size_t i) {
  require_finite(argument, q, 4, i);
  const Eigen::Map<const Quat<double>> m(q + 4 * i);
  if (m.cwiseAbs().maxCoeff() == 0.0) throw InputError(argument, i, "zero quaternion");
  return m;
}

inline void check_key_times(const double* times, std::size_t n,
                            const char* argument = "key_times") {
  if (n == 0) throw InputError(argument, 0, "at least one key is required");
  for (std::size_t i = 0; i < n; ++i) {
    require_finite(argument, times, 1, i);
    if (i > 0 && !(times[i] > times[i - 1])) {
      throw InputError(argument, i, "key times must be strictly increasing");
    }
  }
}

inline void check_samples(const double* samples, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) require_finite("sample_times", samples, 1, i);
}

}  // namespace orientkit::detail
