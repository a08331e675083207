// orientkit — fixed angles and Euler angles in the 12 valid axis orders.
//
//   kind fixed: rotations about the fixed global axes in sequence order,
//               R = R_o3(a3) R_o2(a2) R_o1(a1)               (textbook §2.2.1)
//   kind euler: rotations about the rotating local axes,
//               R = R_o1(a1) R_o2(a2) R_o3(a3)               (textbook §2.2.2, Eq. 2.23)
//   angles[i] belongs to order[i]. Blender's rotation_mode 'XYZ' is fixed "xyz" (R = Rz Ry Rx).
//
// Output ranges of angles_from_quat: Tait–Bryan middle angle in [-π/2, π/2], proper-Euler middle
// angle in [0, π], first and third in (-π, π]; at gimbal lock the third angle is 0.
#pragma once

#include "orientkit/names.hpp"
#include "orientkit/quaternion.hpp"

namespace orientkit {

/// Quaternion of a rotation by `angle` about coordinate axis `axis` (0, 1, 2 = x, y, z).
template <class S>
Quat<S> quat_about_axis(int axis, S angle) {
  Quat<S> q(std::cos(angle / S(2)), S(0), S(0), S(0));
  q[1 + axis] = std::sin(angle / S(2));
  return q;
}

template <class S>
Quat<S> quat_from_angles(const Vec3<S>& a, AxisOrder o, AngleKind kind) {
  const Quat<S> q1 = quat_about_axis(o.axis[0], a[0]);
  const Quat<S> q2 = quat_about_axis(o.axis[1], a[1]);
  const Quat<S> q3 = quat_about_axis(o.axis[2], a[2]);
  if (kind == AngleKind::fixed) return quat_multiply(q3, quat_multiply(q2, q1));
  return quat_multiply(q1, quat_multiply(q2, q3));
}

namespace detail {

/// Wraps an angle into (-π, π].
template <class S>
S wrap_angle(S a) {
  const S two_pi = S(2) * kPi<S>;
  // [-π, π]; within it already, remainder gives a itself (the quotient rounds to 0, a tie to
  // the even 0), so only angles outside it take the call.
  if (!(std::abs(a) <= kPi<S>)) a = std::remainder(a, two_pi);
  if (a <= -kPi<S>) a += two_pi;
  return a;
}

/// Fixed (extrinsic) angles of unit quaternion q for axes (i, j, k): q = q_k(t3) q_j(t2) q_i(t1).
/// Bernardes & Viollet, "Quaternion to Euler angles conversion: a direct, general and
/// computationally efficient method", PLoS ONE 17(11), 2022: a Tait–Bryan sequence is turned into
/// the proper-Euler form by a change of quaternion components, after which the middle angle comes
/// from one atan2 of two hypotenuses and the outer angles from half sum and half difference.
/// `zero_first` chooses which outer angle is set to 0 at gimbal lock.
template <class S>
Vec3<S> fixed_angles_from_quat(const Quat<S>& q, int i, int j, int k, bool zero_first) {
  const bool proper = (i == k);
  const int third = proper ? 3 - i - j : k;
  // Sign of the permutation (i, j, third): e_i x e_j = eps e_third.
  const S eps = ((j - i + 3) % 3 == 1) ? S(1) : S(-1);
  const S w = q[0], qi = q[1 + i], qj = q[1 + j], qk = q[1 + third];
  S a, b, c, d;
  if (proper) {
    a = w;
    b = qi;
    c = qj;
    d = eps * qk;
  } else {
    a = w - qj;
    b = qi + eps * qk;
    c = w + qj;
    d = eps * qk - qi;
  }
  const S r_ab = std::hypot(a, b), r_cd = std::hypot(c, d);
  S t2 = S(2) * std::atan2(r_cd, r_ab);  // [0, π]
  // In the Tait–Bryan form with eps = -1 the third angle enters with the opposite sign.
  const S sigma = (!proper && eps < S(0)) ? S(-1) : S(1);
  const S lock = S(16) * std::numeric_limits<S>::epsilon();
  S t1, t3;
  if (r_ab <= lock || r_cd <= lock) {
    // Gimbal lock: only one combination of the outer angles is determined.
    // t1 - sigma t3 = 2 half_sum when r_cd vanishes; t1 + sigma t3 = -2 half_diff when r_ab does.
    if (r_cd <= lock) {
      const S h = S(2) * std::atan2(b, a);  // = t1 + sigma t3
      if (zero_first) {
        t1 = S(0);
        t3 = sigma * h;
      } else {
        t1 = h;
        t3 = S(0);
      }
    } else {
      const S h = S(-2) * std::atan2(d, c);  // = t1 - sigma t3
      if (zero_first) {
        t1 = S(0);
        t3 = -sigma * h;
      } else {
        t1 = h;
        t3 = S(0);
      }
    }
  } else {
    const S half_sum = std::atan2(b, a), half_diff = std::atan2(d, c);
    t1 = half_sum - half_diff;
    t3 = sigma * (half_sum + half_diff);
  }
  if (!proper) t2 -= kPi<S> / S(2);
  return Vec3<S>(wrap_angle(t1), t2, wrap_angle(t3));
}

}  // namespace detail

/// Angles of q (normalized first) in the given order and kind; ranges as stated at the top.
/// Precondition: q != 0.
template <class S>
Vec3<S> angles_from_quat(const Quat<S>& q, AxisOrder o, AngleKind kind) {
  const Quat<S> u = quat_normalize(q);
  if (kind == AngleKind::fixed) {
    return detail::fixed_angles_from_quat(u, o.axis[0], o.axis[1], o.axis[2], false);
  }
  // Euler o1-o2-o3 equals fixed o3-o2-o1 with the angles reversed (textbook Eq. 2.23); at
  // gimbal lock the zero goes to the Euler third angle, which is the fixed first one.
  const Vec3<S> r = detail::fixed_angles_from_quat(u, o.axis[2], o.axis[1], o.axis[0], true);
  return Vec3<S>(r[2], r[1], r[0]);
}

}  // namespace orientkit
