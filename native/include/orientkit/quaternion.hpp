// orientkit — quaternion algebra and conversions between quaternions, matrices, axis–angle and
// the exponential map.
//
// Conventions (the whole project uses these):
//   * A quaternion is stored w-first, [w, x, y, z] (the textbook's [s, v], Blender's order), as an
//     Eigen::Matrix<S, 4, 1>. It is NOT Eigen::Quaternion, whose storage is x, y, z, w.
//   * q and -q are the same rotation, and so is any non-zero multiple of q.
//   * Column vectors are premultiplied: v' = R v, and the product q2 q1 applies q1 first
//     (textbook Eq. 2.32).
//   * Angles are radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace orientkit {

template <class S>
using Quat = Eigen::Matrix<S, 4, 1>;  // [w, x, y, z]
template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat3 = Eigen::Matrix<S, 3, 3>;

template <class S>
constexpr S kPi = S(3.141592653589793238462643383279502884L);

template <class S>
Quat<S> quat_identity() {
  return Quat<S>(S(1), S(0), S(0), S(0));
}

template <class S>
Vec3<S> quat_vec(const Quat<S>& q) {
  return Vec3<S>(q[1], q[2], q[3]);
}

template <class S>
Quat<S> make_quat(S w, const Vec3<S>& v) {
  return Quat<S>(w, v[0], v[1], v[2]);
}

/// x times 2^-e, where e = ilogb of x's largest magnitude, so that the largest magnitude is in
/// [1, 2). Only exponents change, so nothing rounds, even for denormal x (where 2^-e itself is
/// not representable). x zero or not finite comes back as it is, with e = 0.
template <class Derived>
typename Derived::PlainObject scaled_to_unit_exponent(const Eigen::MatrixBase<Derived>& x, int& e) {
  using S = typename Derived::Scalar;
  const S largest = x.cwiseAbs().maxCoeff();
  e = 0;
  if (!(largest > S(0)) || !std::isfinite(largest) || !x.allFinite()) return x;
  e = std::ilogb(largest);
  const int minus_e = -e;
  return x.unaryExpr([minus_e](S c) { return std::scalbn(c, minus_e); });
}

/// Hamilton product a b (textbook Eq. 2.24): [s1 s2 - v1.v2, s1 v2 + s2 v1 + v1 x v2].
/// As a rotation, a b applies b first, then a.
template <class S>
Quat<S> quat_multiply(const Quat<S>& a, const Quat<S>& b) {
  const Vec3<S> va = quat_vec(a), vb = quat_vec(b);
  return make_quat<S>(a[0] * b[0] - va.dot(vb), a[0] * vb + b[0] * va + va.cross(vb));
}

template <class S>
Quat<S> quat_conjugate(const Quat<S>& q) {
  return Quat<S>(q[0], -q[1], -q[2], -q[3]);
}

/// Inverse of a non-unit quaternion (textbook Eq. 2.27): [s, -v] / |q|^2. Precondition: q != 0.
template <class S>
Quat<S> quat_inverse(const Quat<S>& q) {
  return quat_conjugate(q) / q.squaredNorm();
}

/// q / |q| (textbook Eq. 2.28). Precondition: q != 0.
template <class S>
Quat<S> quat_normalize(const Quat<S>& q) {
  return q / q.norm();
}

/// Rotates v by q v q^-1 (textbook Eq. 2.31); the magnitude of q divides out.
/// Precondition: q != 0.
template <class S>
Vec3<S> quat_rotate(const Quat<S>& q, const Vec3<S>& v) {
  // Expanded form of q v q^-1 for a unit quaternion, applied to q/|q|.
  const Quat<S> u = quat_normalize(q);
  const Vec3<S> uv = quat_vec(u);
  const Vec3<S> t = S(2) * uv.cross(v);
  return v + u[0] * t + uv.cross(t);
}

/// Rotation matrix of q (normalized first). Precondition: q != 0.
template <class S>
Mat3<S> matrix_from_quat(const Quat<S>& q) {
  const Quat<S> u = quat_normalize(q);
  const S w = u[0], x = u[1], y = u[2], z = u[3];
  Mat3<S> m;
  m << S(1) - S(2) * (y * y + z * z), S(2) * (x * y - w * z), S(2) * (x * z + w * y),
      S(2) * (x * y + w * z), S(1) - S(2) * (x * x + z * z), S(2) * (y * z - w * x),
      S(2) * (x * z - w * y), S(2) * (y * z + w * x), S(1) - S(2) * (x * x + y * y);
  return m;
}

/// Unit quaternion of a rotation matrix by Shepperd's method (J. Guidance and Control 1(3),
/// 1978): of the four quantities 4w², 4x², 4y², 4z² computed from the diagonal, the largest is
/// used as the pivot, so the square root never takes a small or cancelling argument — robust
/// near 180°, where the trace-based formula fails. Returns w >= 0.
///
/// Entries beyond 2^500 (~3e150) would overflow the pivot's square and the final norm, and next
/// to them Shepperd's 1 (the scale of a rotation matrix) is below rounding: such a matrix is
/// divided by its RMS singular value |m|_F / √3 first, so that a scaled rotation c R gives R's
/// quaternion. Precondition: m finite.
template <class S>
Quat<S> quat_from_matrix(const Mat3<S>& m_in) {
  Mat3<S> m = m_in;
  const S largest = m.cwiseAbs().maxCoeff();
  if (largest > std::ldexp(S(1), 500)) {
    m /= largest;  // |entries| <= 1: the Frobenius norm cannot overflow
    m *= std::sqrt(S(3)) / m.norm();
  }
  const S tr = m.trace();
  Quat<S> q;
  if (tr >= m(0, 0) && tr >= m(1, 1) && tr >= m(2, 2)) {
    const S r = std::sqrt(S(1) + tr);
    const S s = S(0.5) / r;
    q << S(0.5) * r, (m(2, 1) - m(1, 2)) * s, (m(0, 2) - m(2, 0)) * s, (m(1, 0) - m(0, 1)) * s;
  } else if (m(0, 0) >= m(1, 1) && m(0, 0) >= m(2, 2)) {
    const S r = std::sqrt(S(1) + m(0, 0) - m(1, 1) - m(2, 2));
    const S s = S(0.5) / r;
    q << (m(2, 1) - m(1, 2)) * s, S(0.5) * r, (m(0, 1) + m(1, 0)) * s, (m(0, 2) + m(2, 0)) * s;
  } else if (m(1, 1) >= m(2, 2)) {
    const S r = std::sqrt(S(1) - m(0, 0) + m(1, 1) - m(2, 2));
    const S s = S(0.5) / r;
    q << (m(0, 2) - m(2, 0)) * s, (m(0, 1) + m(1, 0)) * s, S(0.5) * r, (m(1, 2) + m(2, 1)) * s;
  } else {
    const S r = std::sqrt(S(1) - m(0, 0) - m(1, 1) + m(2, 2));
    const S s = S(0.5) / r;
    q << (m(1, 0) - m(0, 1)) * s, (m(0, 2) + m(2, 0)) * s, (m(1, 2) + m(2, 1)) * s, S(0.5) * r;
  }
  q.normalize();
  if (q[0] < S(0)) q = -q;
  return q;
}

/// Unit quaternion of a rotation by `angle` about `axis` (textbook Eq. 2.29):
/// [cos(θ/2), sin(θ/2) axis/|axis|]. Precondition: axis != 0.
template <class S>
Quat<S> quat_from_axis_angle(const Vec3<S>& axis, S angle) {
  const S h = angle / S(2);
  return make_quat<S>(std::cos(h), std::sin(h) * axis.normalized());
}

/// Axis and angle of q (any non-zero magnitude): unit axis, angle in [0, π]; the identity gives
/// axis (1, 0, 0). The vector part is scaled by a power of two on its own before it is normalized,
/// so a vector part far below w (denormal once q is normalized) keeps its direction and gives a
/// unit axis; the angle 2 atan2(|v|, |w|) takes both at that scale (scale invariant).
/// Precondition: q finite, q != 0.
template <class S>
void axis_angle_from_quat(const Quat<S>& q, Vec3<S>& axis, S& angle) {
  Vec3<S> v = quat_vec(q);
  S w = q[0];
  if (w < S(0)) {
    w = -w;
    v = -v;
  }
  if (v.cwiseAbs().maxCoeff() == S(0)) {
    axis = Vec3<S>::UnitX();
    angle = S(0);
    return;
  }
  int e = 0;
  const Vec3<S> vs = scaled_to_unit_exponent(v, e);
  const S s = vs.norm();  // in [1, 2√3]
  axis = vs / s;
  // w 2^-e overflows only where |v| = s 2^e is far below w, and then s 2^e does not.
  const S ws = std::scalbn(w, -e);
  angle = S(2) * (std::isfinite(ws) ? std::atan2(s, ws) : std::atan2(std::scalbn(s, e), w));
}

/// Exponential map (Grassia, J. Graphics Tools 3(3), 1998): the rotation by |v| about v/|v|.
/// sin(θ/2)/θ uses its Taylor series near θ = 0, so tiny and zero vectors are exact.
template <class S>
Quat<S> quat_from_expmap(const Vec3<S>& v) {
  const S theta = v.stableNorm();  // |v|² would overflow for |v| > 1e154
  if (!std::isfinite(theta)) {
    // |v| beyond the double maximum: |v/2| is not (halving is exact), and it is all that is needed.
    const Vec3<S> h = v / S(2);
    const S half = h.stableNorm();
    return make_quat<S>(std::cos(half), (std::sin(half) / half) * h);
  }
  S half_sinc;  // sin(θ/2) / θ
  if (theta < S(0.01)) {
    // Grassia's series 1/2 - θ²/48 + θ⁴/3840; the next term, θ⁶/645120, is below double
    // rounding for θ < 0.01.
    const S theta2 = theta * theta;
    half_sinc = S(0.5) - theta2 / S(48) + theta2 * theta2 / S(3840);
  } else {
    half_sinc = std::sin(theta / S(2)) / theta;
  }
  return make_quat<S>(std::cos(theta / S(2)), half_sinc * v);
}

/// Exponential map of q (any non-zero magnitude), |v| <= π (Grassia's reparameterization: q is
/// taken with w >= 0, so the shorter of the two equivalent rotation vectors is returned): the
/// angle times the unit axis of axis_angle_from_quat. Precondition: q finite, q != 0.
template <class S>
Vec3<S> expmap_from_quat(const Quat<S>& q) {
  Vec3<S> axis;
  S angle;
  axis_angle_from_quat(q, axis, angle);
  return angle * axis;
}

/// Quaternion logarithm of a unit quaternion: the pure vector θ/2 · axis with |.| <= π/2 when
/// w >= 0 (and up to π otherwise). Used by squad.
template <class S>
Vec3<S> quat_log(const Quat<S>& u) {
  const Vec3<S> v = quat_vec(u);
  const S s = v.stableNorm();  // no under/overflow for tiny or huge v
  if (s == S(0)) return Vec3<S>::Zero();
  return (std::atan2(s, u[0]) / s) * v;
}

/// Quaternion exponential of a pure vector: [cos|v|, sin|v| v/|v|].
template <class S>
Quat<S> quat_exp(const Vec3<S>& v) {
  return quat_from_expmap<S>(S(2) * v);
}

}  // namespace orientkit
