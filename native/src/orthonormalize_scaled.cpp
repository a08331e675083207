// orientkit — orthonormalize_scaled: the repair of an owner's scaled 3×3 basis (rotation times
// per-column scale, possibly mirrored), split into scale and rotation part, both kept here so
// that the add-on does no matrix arithmetic of its own.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

#include "checks.hpp"
#include "orientkit/batch.hpp"

namespace orientkit::batch {
namespace {

using M = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using MapM = Eigen::Map<const M>;
using OutM = Eigen::Map<M>;

/// max |XᵀX − I|: the orthonormality error of the columns of x.
double orthonormality_error(const M& x) {
  return (x.transpose() * x - M::Identity()).cwiseAbs().maxCoeff();
}

}  // namespace

void orthonormalize_scaled(const double* m, OrthoMethod method, bool keep_scale, double* out,
                           double* error_before, double* error_after, std::size_t n,
                           double scale_tolerance, std::int32_t* columns_reset) {
  // First pass: every matrix's signed column scales and its rotation part, so that a zero column
  // anywhere is reported before a problem of the repair itself.
  std::vector<double> scale(3 * n), part(9 * n);
  for (std::size_t i = 0; i < n; ++i) {
    detail::require_finite("m", m, 9, i);
    const M mi = MapM(m + 9 * i);
    Eigen::Vector3d s;
    M unit;
    for (Eigen::Index j = 0; j < 3; ++j) {
      // Divided by the largest entry first: the length does not underflow, and the direction
      // is exact even where the length itself overflows.
      const double largest = mi.col(j).cwiseAbs().maxCoeff();
      if (largest == 0.0) throw InputError("m", i, "zero column");
      const Eigen::Vector3d c = mi.col(j) / largest;
      const double length = c.norm();
      s[j] = largest * length;
      if (!std::isfinite(s[j])) throw InputError("m", i, "column length overflows");
      unit.col(j) = c / length;
    }
    if (unit.col(0).dot(unit.col(1).cross(unit.col(2))) < 0.0) {
      s = -s;
      unit = -unit;
    }
    Eigen::Map<Eigen::Vector3d>(scale.data() + 3 * i) = s;
    OutM(part.data() + 9 * i) = unit;
    error_before[i] = orthonormality_error(unit);
  }
  orthonormalize(part.data(), method, out, n);
  for (std::size_t i = 0; i < n; ++i) {
    OutM r(out + 9 * i);
    error_after[i] = orthonormality_error(r);
    Eigen::Map<Eigen::Vector3d> s(scale.data() + 3 * i);
    std::int32_t reset = 0;
    if (keep_scale && scale_tolerance > 0.0) {
      for (Eigen::Index j = 0; j < 3; ++j) {
        const double length = std::abs(s[j]);
        if (length != 1.0 && std::abs(length - 1.0) <= scale_tolerance) {
          s[j] = s[j] < 0.0 ? -1.0 : 1.0;
          ++reset;
        }
      }
    }
    if (columns_reset != nullptr) columns_reset[i] = reset;
    if (keep_scale) {
      r = r * s.asDiagonal();
    } else if (s[0] < 0.0) {
      r = -r;
    }
  }
}

}  // namespace orientkit::batch
