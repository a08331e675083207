// orientkit — repairing drifted rotation matrices.
//
// Matrix columns are the object's local axes.
//   cross   (textbook Fig. 2.14 on the columns): x = c0/|c0|, z = (x × c1)/|x × c1|, y = z × x.
//           Column 0 keeps its direction exactly; the result is always a rotation.
//   nearest the rotation closest in the Frobenius norm: the orthogonal polar factor, which for
//           det > 0 is a rotation (det +1).
#pragma once

#include "orientkit/quaternion.hpp"

namespace orientkit {

enum class OrthoStatus { ok, zero_column, parallel_columns, non_positive_determinant };

template <class S>
OrthoStatus orthonormalize_cross(const Mat3<S>& m, Mat3<S>& out) {
  // Dividing by the largest entry of the two columns used keeps their norms from under- or
  // overflowing (column 2 plays no part in Fig. 2.14, not even in the rounding).
  const S scale = m.template leftCols<2>().cwiseAbs().maxCoeff();
  if (!(scale > S(0))) return OrthoStatus::zero_column;
  const Vec3<S> c0 = m.col(0) / scale, c1 = m.col(1) / scale;
  const S n0 = c0.norm(), n1 = c1.norm();
  if (!(n0 > S(0)) || !(n1 > S(0))) return OrthoStatus::zero_column;
  const Vec3<S> x = c0 / n0;
  const Vec3<S> zc = x.cross(c1);
  const S nz = zc.norm();
  // Relative test: |x × c1| / |c1| is the sine of the angle between the two columns.
  if (!(nz > S(16) * std::numeric_limits<S>::epsilon() * n1)) {
    return OrthoStatus::parallel_columns;
  }
  const Vec3<S> z = zc / nz;
  out.col(0) = x;
  out.col(1) = z.cross(x);
  out.col(2) = z;
  return OrthoStatus::ok;
}

/// Polar factor by Newton's iteration X <- (ζX + (ζX)^-T) / 2 with Higham's Frobenius-norm
/// scaling ζ = (|X^-1|_F / |X|_F)^(1/2) (N. J. Higham, "Computing the polar decomposition — with
/// applications", SIAM J. Sci. Stat. Comput. 7(4), 1986). It converges quadratically for any
/// non-singular matrix; a drifted rotation needs two or three steps. The inverse transpose of a
/// 3×3 matrix is its cofactor matrix over the determinant.
template <class S>
OrthoStatus orthonormalize_nearest(const Mat3<S>& m, Mat3<S>& out) {
  const S scale = m.cwiseAbs().maxCoeff();
  if (!(scale > S(0))) return OrthoStatus::non_positive_determinant;
  Mat3<S> x = m / scale;  // det > 0 is scale invariant; avoids overflow in the cofactors
  S det = x.col(0).dot(x.col(1).cross(x.col(2)));
  if (!(det > S(32) * std::numeric_limits<S>::epsilon())) {
    return OrthoStatus::non_positive_determinant;
  }
  const S tol = S(8) * std::numeric_limits<S>::epsilon();
  for (int iter = 0; iter < 100; ++iter) {
    Mat3<S> cof;
    cof.col(0) = x.col(1).cross(x.col(2));
    cof.col(1) = x.col(2).cross(x.col(0));
    cof.col(2) = x.col(0).cross(x.col(1));
    det = x.col(0).dot(cof.col(0));
    const Mat3<S> inv_t = cof / det;  // X^-T
    // Scaling pays off only far from convergence; near it, it would spoil quadratic convergence.
    S zeta = std::sqrt(std::sqrt(inv_t.squaredNorm() / x.squaredNorm()));
    if (std::abs(zeta - S(1)) < S(1e-2)) zeta = S(1);
    const Mat3<S> next = S(0.5) * (zeta * x + inv_t / zeta);
    const S change = (next - x).cwiseAbs().maxCoeff();
    x = next;
    if (change <= tol) break;
  }
  out = x;
  return OrthoStatus::ok;
}

}  // namespace orientkit
