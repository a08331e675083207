// orientkit — interpolation of orientations: slerp, nlerp, squad, and the textbook's comparison
// schemes (axis–angle interpolation of Fig. 2.22; direct interpolation of angles, exponential
// maps or matrices is plain linear interpolation of their components).
//
// Quaternions are [w, x, y, z]. Slerp takes the shortest path unless asked not to
// (q1 -> -q1 when q0·q1 < 0). Piecewise interpolation holds the first/last key outside the key
// range (Blender's constant extrapolation).
#pragma once

#include <algorithm>
#include <cstddef>

#include "orientkit/quaternion.hpp"

namespace orientkit {

/// normalize((1 - t) q0 + t q1) for unit q0, q1 with q0·q1 >= 0 (the norm is then at least
/// 1/√2 for t in [0, 1], and at least 1 outside). Beyond |t| = 1 it is computed as
/// sign(t) normalize(q0 / t + (q1 - q0)): 1 - t would round to -t beyond 2^53 (identical keys
/// then cancel to zero) and t q1 overflow for |t| near the double maximum.
template <class S>
Quat<S> lerp_normalized(const Quat<S>& q0, const Quat<S>& q1, S t) {
  if (std::abs(t) <= S(1)) return quat_normalize<S>((S(1) - t) * q0 + t * q1);
  const Quat<S> r = q0 / t + (q1 - q0);
  const S largest = r.cwiseAbs().maxCoeff();  // q0 / t alone can be denormal
  // Zero only when q1 rounds to (1 - 1/t) q0: the keys are one rotation, q0.
  if (!(largest > S(0))) return q0;
  const Quat<S> u = (r / largest).normalized();
  return t < S(0) ? Quat<S>(-u) : u;
}

/// (x - t0) / (t1 - t0) for t0 <= x <= t1, also where t1 - t0 overflows (key times near ±the
/// double maximum): the halves' difference does not, and the ratio is the same.
inline double segment_fraction(double x, double t0, double t1) {
  const double h = t1 - t0;
  if (std::isfinite(h)) return (x - t0) / h;
  return (x / 2 - t0 / 2) / (t1 / 2 - t0 / 2);
}

/// Per-segment slerp constants: the angle θ between the two unit keys and the unit quaternion
/// `perp` orthogonal to q0 in their plane, computed once per key pair, so that a sample is
/// q(t) = cos(tθ) q0 + sin(tθ) perp: one sine and cosine pair and no division.
template <class S>
struct SlerpSegment {
  Quat<S> q0, q1;                  // unit, q1 already on q0's side when the shortest path is taken
  Quat<S> perp = Quat<S>::Zero();  // unit, q0·perp = 0, q1 = cos θ q0 + sin θ perp
  S theta = S(0);
  bool linear = true;  // angle too small (or too close to π) for the trigonometric form

  SlerpSegment() = default;
  SlerpSegment(const Quat<S>& a, const Quat<S>& b, bool shortest = true)
      : q0(quat_normalize(a)), q1(quat_normalize(b)) {
    S d = q0.dot(q1);
    if (shortest && d < S(0)) {
      q1 = -q1;
      d = -d;
    }
    // The angle from atan2 of the chord lengths is accurate at both ends of [0, π], where acos(d)
    // loses half the digits.
    theta = S(2) * std::atan2((q1 - q0).norm(), (q1 + q0).norm());
    // q1 - (q0·q1) q0 has length sin θ. It is formed from the chord c = q1 ∓ q0 (whichever is
    // the shorter; its components are exact differences) as c - (c·q0) q0, the same vector, so
    // its error is relative to sin θ, not to 1: q1 - d q0 directly would leave perp off unit
    // and off orthogonal by ε / sin θ, 1e-4 for keys 1e-12 from antipodal (shortest=false).
    const Quat<S> c = d < S(0) ? Quat<S>(q1 + q0) : Quat<S>(q1 - q0);
    const Quat<S> w = c - c.dot(q0) * q0;
    const S sin_theta = w.norm();
    linear = sin_theta < S(64) * std::numeric_limits<S>::epsilon();
    if (!linear) {
      perp = w / sin_theta;
      perp -= perp.dot(q0) * q0;  // a second projection: orthogonal to q0 to rounding
      perp.normalize();
    }
  }

  Quat<S> operator()(S t) const {
    if (t == S(0)) return q0;
    if (t == S(1)) return q1;
    if (linear) {
      // Identical keys (θ ≈ 0): any blend is exact. Antipodal keys with shortest=false (θ ≈ π)
      // have no unique great circle; nlerp through them would pass through zero, so the
      // result is rotated about an axis perpendicular to q0 in the (q0, q1) plane instead.
      if (theta < S(1)) return lerp_normalized(q0, q1, t);
      const Quat<S> other(-q0[1], q0[0], -q0[3], q0[2]);  // unit, orthogonal to q0
      const S angle = angle_at(t);
      return std::cos(angle) * q0 + std::sin(angle) * other;
    }
    const S angle = angle_at(t);
    return std::cos(angle) * q0 + std::sin(angle) * perp;
  }

  /// t θ; where it overflows (|t| beyond ~5e307), t is first reduced modulo the period 2π / θ
  /// of the arc (exactly: fmod), which only rounding of the period itself changes.
  S angle_at(S t) const {
    const S angle = t * theta;
    if (std::isfinite(angle)) return angle;
    return std::fmod(t, S(2) * kPi<S> / theta) * theta;
  }
};

/// cos δ - 1 and sin δ by their Taylor polynomials to δ¹⁸ and δ¹⁷, for |δ| <= π/4, where the
/// first terms left out are below 1e-19: as accurate as the library's cos and sin (about one
/// rounding), with no branch and no table. V is S or a GCC/Clang vector of S (every lane takes
/// the same operations).
template <class S, class V>
EIGEN_ALWAYS_INLINE void cos_minus_one_and_sin(const V& d, V& cos_minus_one, V& sin) {
  const V d2 = d * d;
  cos_minus_one =
      d2 * (S(-1) / S(2) +
            d2 * (S(1) / S(24) +
                  d2 * (S(-1) / S(720) +
                        d2 * (S(1) / S(40320) +
                              d2 * (S(-1) / S(3628800) +
                                    d2 * (S(1) / S(479001600) +
                                          d2 * (S(-1) / S(87178291200.0) +
                                                d2 * (S(1) / S(20922789888000.0) +
                                                      d2 * (S(-1) / S(6402373705728000.0))))))))));
  sin = d + d * d2 *
                (S(-1) / S(6) +
                 d2 * (S(1) / S(120) +
                       d2 * (S(-1) / S(5040) +
                             d2 * (S(1) / S(362880) +
                                   d2 * (S(-1) / S(39916800) +
                                         d2 * (S(1) / S(6227020800.0) +
                                               d2 * (S(-1) / S(1307674368000.0) +
                                                     d2 * (S(1) / S(355687428096000.0)))))))));
}

/// Slerp samples of one shortest-path segment (θ <= π/2) without a sine or cosine per sample.
/// About the middle of the segment the arc q(u) = cos(uθ) q0 + sin(uθ) perp is
///   q(u) = mid + (cos δ - 1) mid + sin δ tangent,   δ = (u - 1/2) θ, |δ| <= π/4,
/// with mid = q(1/2) and tangent = -sin(θ/2) q0 + cos(θ/2) perp, its unit tangent there; the
/// sine and cosine of δ come from cos_minus_one_and_sin. Precondition: !seg.linear. (A longer
/// arc, θ up to π, leaves |δ| <= π/2, where the polynomials are still within 1e-13.)
template <class S>
struct SlerpSampler {
  Quat<S> mid = Quat<S>::Zero(), tangent = Quat<S>::Zero();
  S theta = S(0);

  SlerpSampler() = default;
  explicit SlerpSampler(const SlerpSegment<S>& seg) : theta(seg.theta) {
    const S c = std::cos(theta / S(2)), s = std::sin(theta / S(2));
    mid = c * seg.q0 + s * seg.perp;
    tangent = c * seg.perp - s * seg.q0;
  }

  /// cos δ - 1 and sin δ at parameter u (V: S or a vector of S; u - 1/2 is exact for u >= 1/4).
  template <class V>
  EIGEN_ALWAYS_INLINE void cos_minus_one_and_sin_at(const V& u, V& cos_minus_one, V& sin) const {
    const V d = (u - S(0.5)) * theta;
    cos_minus_one_and_sin<S>(d, cos_minus_one, sin);
  }

  /// The slerp at u in [0, 1].
  Quat<S> operator()(S u) const {
    S cm1, sn;
    cos_minus_one_and_sin_at(u, cm1, sn);
    return mid + (cm1 * mid + sn * tangent);
  }
};

/// Spherical linear interpolation (Shoemake 1985). Precondition: q0, q1 != 0.
template <class S>
Quat<S> slerp(const Quat<S>& q0, const Quat<S>& q1, S t, bool shortest = true) {
  return SlerpSegment<S>(q0, q1, shortest)(t);
}

/// Normalized linear interpolation along the shorter arc. Precondition: q0, q1 != 0, and
/// q0 and q1 not antipodal after the sign choice (impossible: the sign choice makes q0·q1 >= 0).
template <class S>
Quat<S> nlerp(const Quat<S>& a, const Quat<S>& b, S t) {
  const Quat<S> q0 = quat_normalize(a);
  Quat<S> q1 = quat_normalize(b);
  if (q0.dot(q1) < S(0)) q1 = -q1;
  return lerp_normalized(q0, q1, t);
}

/// Flips signs along a sequence of unit quaternions so that consecutive ones have q_i·q_{i+1} >= 0.
template <class S>
void make_continuous(Quat<S>* q, std::size_t n) {
  for (std::size_t i = 1; i < n; ++i) {
    if (q[i - 1].dot(q[i]) < S(0)) q[i] = -q[i];
  }
}

/// Squad control points for unit, sign-continuous keys q[0..n) at strictly increasing times t.
/// Shoemake's inner quadrangle points a_i (leaving key i) and b_i (arriving at key i) are built
/// from one tangent T_i per key (a pure quaternion, per unit time, in key i's local frame):
///   a_i = q_i exp((h_i T_i - L_i) / 2),   b_i = q_i exp((L_{i-1} - h_{i-1} T_i) / 2),
/// with L_i = log(q_i^-1 q_{i+1}) and h_i = t_{i+1} - t_i. Then the derivative of squad on both
/// sides of key i is q_i T_i, so the curve is C¹ at interior keys for any key spacing.
/// T_i is the derivative of the parabola through the three log points (Bessel's tangent),
///   T_i = (h_i L_{i-1} / h_{i-1} + h_{i-1} L_i / h_i) / (h_{i-1} + h_i),
/// which is Shoemake's -(log(q_i^-1 q_{i+1}) + log(q_i^-1 q_{i-1}))/4 rule for uniform spacing.
/// The end keys use T = L / h, so a_0 = q_0 and b_{n-1} = q_{n-1}. Shoemake's exp/log need the
/// offsets (h_i T_i - L_i)/2 and (L_{i-1} - h_{i-1} T_i)/2 to stay below π/2 in norm; where very
/// uneven spacing of large turns would break that, T_i is shortened (see below).
template <class S>
void squad_controls(const double* t, const Quat<S>* q, std::size_t n, Quat<S>* a, Quat<S>* b) {
  if (n == 0) return;
  if (n == 1) {
    a[0] = b[0] = q[0];
    return;
  }
  auto log_rel = [&](std::size_t i) {  // L_i
    return quat_log<S>(quat_multiply(quat_conjugate(q[i]), q[i + 1]));
  };
  Vec3<S> l_prev = log_rel(0);
  a[0] = b[0] = q[0];  // b[0] and a[n-1] are never used; set so no output is uninitialized
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Vec3<S> l_next = log_rel(i);
    // Only the ratio of the two spacings matters (the tangent is used as h T): they are taken
    // relative to the larger one, so denormal spacings (where 1 / (h0 + h1) overflowed) and
    // spacings near or beyond the double maximum give the controls of spacings near 1. The
    // smaller one is kept at least 2^-502 (float: 2^-54), so that h1 / h0 and the norms below
    // stay finite: only spacing ratios beyond ~1e151 are changed (to that ratio).
    double d0 = t[i] - t[i - 1], d1 = t[i + 1] - t[i];
    if (!std::isfinite(d0) || !std::isfinite(d1)) {
      d0 = t[i] / 2 - t[i - 1] / 2;
      d1 = t[i + 1] / 2 - t[i] / 2;
    }
    const double big = std::max(d0, d1);
    const S least = std::ldexp(S(1), std::numeric_limits<S>::min_exponent / 2 + 8);
    const S h0 = std::max(static_cast<S>(d0 / big), least),
            h1 = std::max(static_cast<S>(d1 / big), least);
    Vec3<S> tangent = (h1 / h0 * l_prev + h0 / h1 * l_next) / (h0 + h1);
    // With large turns between unevenly spaced keys the offsets of a_i and b_i from q_i can
    // exceed a quarter turn, where slerp toward them leaves q_i's hemisphere and the derivative
    // above no longer holds. The tangent is then shortened (both sides alike, so C¹ is kept)
    // until both offsets are within π/2. λ = 0 always qualifies: |L| <= π/2.
    auto fits = [&](S lambda) {
      const S lim = kPi<S> / S(2);
      return ((h1 * lambda * tangent - l_next) / S(2)).norm() <= lim &&
             ((l_prev - h0 * lambda * tangent) / S(2)).norm() <= lim;
    };
    if (!fits(S(1))) {
      S lo = S(0), hi = S(1);
      for (int it = 0; it < 40; ++it) {
        const S mid = (lo + hi) / S(2);
        (fits(mid) ? lo : hi) = mid;
      }
      tangent *= lo;
    }
    a[i] = quat_multiply(q[i], quat_exp<S>((h1 * tangent - l_next) / S(2)));
    b[i] = quat_multiply(q[i], quat_exp<S>((l_prev - h0 * tangent) / S(2)));
    l_prev = l_next;
  }
  a[n - 1] = b[n - 1] = q[n - 1];
}

/// One squad segment from the segments of its two inner slerps, SlerpSegment(p, q, false) and
/// SlerpSegment(a, b, false), made once per key pair (see below).
template <class S>
Quat<S> squad(const SlerpSegment<S>& pq, const SlerpSegment<S>& ab, S t) {
  return slerp(pq(t), ab(t), S(2) * t * (S(1) - t), false);
}

/// One squad segment: slerp(slerp(p, q, t), slerp(a, b, t), 2t(1-t)), inner slerps along the
/// great circle as given (no sign flip), as Shoemake defines it.
template <class S>
Quat<S> squad(const Quat<S>& p, const Quat<S>& a, const Quat<S>& b, const Quat<S>& q, S t) {
  return squad(SlerpSegment<S>(p, q, false), SlerpSegment<S>(a, b, false), t);
}

/// Axis–angle interpolation of textbook Fig. 2.22: the axis is turned from axis0 toward axis1
/// about axis0 × axis1 by the fraction t of the angle between them, and the angle is linearly
/// interpolated. Axes must be non-zero; they are normalized first.
template <class S>
void axis_angle_lerp(const Vec3<S>& axis0, S angle0, const Vec3<S>& axis1, S angle1, S t,
                     Vec3<S>& axis, S& angle) {
  const Vec3<S> a0 = axis0.normalized(), a1 = axis1.normalized();
  const Vec3<S> c = a0.cross(a1);
  const S between = std::atan2(c.norm(), a0.dot(a1));
  if (c.norm() <= S(64) * std::numeric_limits<S>::epsilon()) {
    // Parallel axes keep axis0; antiparallel axes have no unique turning plane, so they turn
    // about any axis perpendicular to axis0.
    if (between < S(1)) {
      axis = a0;
    } else {
      const Vec3<S> helper = std::abs(a0[0]) < S(0.9) ? Vec3<S>::UnitX() : Vec3<S>::UnitY();
      const Vec3<S> perp = a0.cross(helper).normalized();
      axis = quat_rotate(quat_from_axis_angle(perp, t * between), a0);
    }
  } else {
    axis = quat_rotate(quat_from_axis_angle(c, t * between), a0);
  }
  angle = (S(1) - t) * angle0 + t * angle1;
}

/// Index of the segment [times[i], times[i+1]] holding x, for times[0] < x < times[n-1].
/// `hint` is the previous answer; sorted sample streams advance it in O(1).
inline std::size_t find_segment(const double* times, std::size_t n, double x, std::size_t hint) {
  if (hint + 1 < n && times[hint] <= x && x <= times[hint + 1]) return hint;
  if (hint + 2 < n && times[hint + 1] <= x && x <= times[hint + 2]) return hint + 1;
  const double* it = std::upper_bound(times, times + n, x);
  return static_cast<std::size_t>(it - times) - 1;
}

}  // namespace orientkit
