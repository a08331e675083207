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

/// Fig. 2.14 on unit columns. Each column is scaled by a power of two on its own (exact), so
/// columns of any two sizes (1e-300 beside 1e300) are normalized without under- or overflow:
/// only their directions matter, and column 2 plays no part at all. z = x × u1 (u1 = c1 / |c1|)
/// has length sin α, α the angle between the columns, but an absolute error of ~ε, so its
/// direction, and its orthogonality to x, are accurate only to ε / sin α; for sin α < 1/2 a
/// second projection z - (x·z) x restores orthogonality to rounding, and the result is then a
/// rotation to ~1e-15 however small α is (its plane is that of the columns to ε / sin α: the
/// input's own rounding). Columns with sin α <= 16 ε are parallel to rounding: there is no plane to
/// keep.
template <class S>
OrthoStatus orthonormalize_cross(const Mat3<S>& m, Mat3<S>& out) {
  const Vec3<S> c0 = m.col(0), c1 = m.col(1);
  if (!(c0.cwiseAbs().maxCoeff() > S(0)) || !(c1.cwiseAbs().maxCoeff() > S(0))) {
    return OrthoStatus::zero_column;
  }
  // Only columns whose squared norm could under- or overflow take the (slower) exact scaling.
  auto direction = [](const Vec3<S>& c) {
    const S largest = c.cwiseAbs().maxCoeff();
    const S lo = std::ldexp(S(1), std::numeric_limits<S>::min_exponent / 2 + 4);
    if (largest > lo && largest < S(1) / lo) return Vec3<S>(c.normalized());
    int e = 0;
    return Vec3<S>(scaled_to_unit_exponent(c, e).normalized());
  };
  const Vec3<S> x = direction(c0), u1 = direction(c1);
  Vec3<S> z = x.cross(u1);
  const S sine = z.norm();
  if (!(sine > S(16) * std::numeric_limits<S>::epsilon())) return OrthoStatus::parallel_columns;
  z /= sine;
  if (sine < S(0.5)) {  // above, x·z is a few ε already (the common case: drift)
    z -= x.dot(z) * x;
    z.normalize();
  }
  out.col(0) = x;
  out.col(1) = z.cross(x);
  out.col(2) = z;
  return OrthoStatus::ok;
}

/// Polar factor of a matrix close to orthogonal by the Newton–Schulz iteration
/// X <- X (3I - XᵀX) / 2 = X - X E / 2, E = XᵀX - I (Björck and Bowie 1971; Higham, "Functions of
/// Matrices", SIAM 2008, §8.3): matrix products only, no inverse. A singular value σ with
/// σ² = 1 + η goes to σ'² = 1 - (3η² - η³)/4, and |η| <= |E|_F. The iteration runs only when
/// |E|_F <= 1/2 (σ² in [1/2, 3/2]) at the start, and stops after the step that starts with
/// (3/4) |E|_F² <= ε/8. A drifted rotation (|E|_F ~ 1e-2) takes three steps, one accumulated in
/// float (|E|_F ~ 1e-6) two. Returns false, writing nothing, when x is not that close to
/// orthogonal (or is not finite). The caller checks the determinant: the iteration keeps its sign.
template <class S>
bool polar_newton_schulz(const Mat3<S>& x, Mat3<S>& out) {
  Vec3<S> c0 = x.col(0), c1 = x.col(1), c2 = x.col(2);
  const S last = std::numeric_limits<S>::epsilon() / S(6);  // (3/4) |E|² <= ε/8
  for (int iter = 0; iter < 8; ++iter) {
    // E = XᵀX - I, symmetric: six column dot products.
    const S e00 = c0.squaredNorm() - S(1), e11 = c1.squaredNorm() - S(1),
            e22 = c2.squaredNorm() - S(1), e01 = c0.dot(c1), e02 = c0.dot(c2), e12 = c1.dot(c2);
    const S err2 = e00 * e00 + e11 * e11 + e22 * e22 + S(2) * (e01 * e01 + e02 * e02 + e12 * e12);
    if (!(err2 <= S(0.25))) return false;
    const S h00 = S(0.5) * e00, h11 = S(0.5) * e11, h22 = S(0.5) * e22, h01 = S(0.5) * e01,
            h02 = S(0.5) * e02, h12 = S(0.5) * e12;
    const Vec3<S> n0 = c0 - (h00 * c0 + h01 * c1 + h02 * c2);
    const Vec3<S> n1 = c1 - (h01 * c0 + h11 * c1 + h12 * c2);
    const Vec3<S> n2 = c2 - (h02 * c0 + h12 * c1 + h22 * c2);
    c0 = n0;
    c1 = n1;
    c2 = n2;
    if (err2 <= last) {
      out.col(0) = c0;
      out.col(1) = c1;
      out.col(2) = c2;
      return true;
    }
  }
  return false;  // not reached from |E|_F <= 1/2: 0.5 -> 0.19 -> 0.027 -> 5e-4 -> 2e-7 -> done
}

/// Polar factor by Newton's iteration X <- (ζX + (ζX)^-T) / 2 with Higham's Frobenius-norm
/// scaling ζ = (|X^-1|_F / |X|_F)^(1/2) (N. J. Higham, "Computing the polar decomposition — with
/// applications", SIAM J. Sci. Stat. Comput. 7(4), 1986). It converges quadratically for any
/// non-singular matrix; a drifted rotation needs two or three steps. The inverse transpose of a
/// 3×3 matrix is its cofactor matrix over the determinant. Matrices close to orthogonal (the
/// common case: drift) take the cheaper Newton–Schulz iteration above instead.
template <class S>
OrthoStatus orthonormalize_nearest(const Mat3<S>& m, Mat3<S>& out) {
  // Close to a rotation already (|MᵀM - I|_F <= 1/2: its determinant is at least 0.35 in
  // magnitude, so only its sign needs checking).
  Mat3<S> polar;
  if (polar_newton_schulz(m, polar)) {
    if (!(m.col(0).dot(m.col(1).cross(m.col(2))) > S(0))) {
      return OrthoStatus::non_positive_determinant;
    }
    out = polar;
    return OrthoStatus::ok;
  }
  const S scale = m.cwiseAbs().maxCoeff();
  if (!(scale > S(0))) return OrthoStatus::non_positive_determinant;
  Mat3<S> x = m / scale;  // det > 0 is scale invariant; avoids overflow in the cofactors
  S det = x.col(0).dot(x.col(1).cross(x.col(2)));
  if (!(det > S(32) * std::numeric_limits<S>::epsilon())) {
    return OrthoStatus::non_positive_determinant;
  }
  // Scaled to an RMS singular value of 1 (the polar factor does not change), a scaled rotation
  // is close to orthogonal too.
  if (polar_newton_schulz<S>(x * (std::sqrt(S(3)) / x.norm()), out)) return OrthoStatus::ok;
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
    // Close to orthogonal now: the Newton–Schulz steps finish without inverses (and without
    // the last Newton step, which only confirms convergence).
    if (change < S(1e-2) && polar_newton_schulz(x, out)) return OrthoStatus::ok;
  }
  out = x;
  return OrthoStatus::ok;
}

}  // namespace orientkit
