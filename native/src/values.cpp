// orientkit — rotation channel values: rows of a representation to and from unit quaternions,
// continuous along a sequence (see values.hpp and continuity.hpp for the rules).
#include "orientkit/values.hpp"

#include <algorithm>
#include <cmath>

#include "checks.hpp"
#include "continuity.hpp"
#include "orientkit/bake.hpp"

namespace orientkit {
namespace detail {
namespace {
constexpr double kTwoPi = 2.0 * kPi<double>;
}  // namespace

using Q = Quat<double>;
using V = Vec3<double>;

AngleKind kind_of(Representation r) {
  return r == Representation::euler ? AngleKind::euler : AngleKind::fixed;
}

bool is_angles(Representation r) {
  return r == Representation::fixed || r == Representation::euler;
}

/// A unit axis from an axis-angle row's axis of any finite size (zero stays zero).
V unit_axis(const double* p) {
  const V axis(p[0], p[1], p[2]);
  const double scale = axis.cwiseAbs().maxCoeff();
  return scale > 0.0 ? V((axis / scale).normalized()) : V::Zero();
}

double nearest_turn(double a, double ref) { return a + kTwoPi * std::round((ref - a) / kTwoPi); }

/// Of the angle triples equal to `a` (the other branch of the middle angle, and whole turns of
/// every angle), the one nearest `ref`.
V nearest_angles(const V& a, const V& ref, AxisOrder o, const double* tie_ref) {
  V cand[2];
  double dist[2];
  for (int k = 0; k < 3; ++k) cand[0][k] = nearest_turn(a[k], ref[k]);
  dist[0] = (cand[0] - ref).norm();
  // The other branch's outer angles are a half turn (mod 2π) from these, so each is at least
  // π − 1 from ref where this branch is within 1 of it: it is then more than 1e-3 farther (no
  // tie), whatever the rounding of angles this small, and this branch is the one.
  if (dist[0] < 1.0 && a.cwiseAbs().maxCoeff() <= 1e6 && ref.cwiseAbs().maxCoeff() <= 1e6) {
    return cand[0];
  }
  const bool proper = o.axis[0] == o.axis[2];
  const V dual(a[0] + kPi<double>, proper ? -a[1] : kPi<double> - a[1], a[2] + kPi<double>);
  for (int k = 0; k < 3; ++k) cand[1][k] = nearest_turn(dual[k], ref[k]);
  dist[1] = (cand[1] - ref).norm();
  // Next to gimbal lock both branches can be (nearly) as close to the reference; rounding
  // alone would then choose. `tie_ref` (where the path is heading) decides instead.
  if (tie_ref != nullptr && std::abs(dist[0] - dist[1]) < 1e-3) {
    const Eigen::Map<const V> t(tie_ref);
    return (cand[0] - t).norm() <= (cand[1] - t).norm() ? cand[0] : cand[1];
  }
  return dist[0] <= dist[1] ? cand[0] : cand[1];
}

/// Axis–angle rows [angle, x, y, z] that start a sequence at the identity have an arbitrary
/// axis; they take the axis of the first turned row, so that linear interpolation of the
/// channels does not blend two axes as the turn begins.
void leading_identity_axes(double* rows, std::size_t n) {
  std::size_t first = 0;
  while (first < n && rows[4 * first] == 0.0) ++first;
  if (first == 0 || first == n) return;
  for (std::size_t i = 0; i < first; ++i)
    std::copy(rows + 4 * first + 1, rows + 4 * first + 4, rows + 4 * i + 1);
}

void write_values(const Q& q, Representation r, AxisOrder o, const double* ref, double* out,
                  const double* tie_ref) {
  switch (r) {
    case Representation::quaternion: {
      Q u = q;
      if (ref != nullptr && u.dot(Eigen::Map<const Q>(ref)) < 0.0) u = -u;
      std::copy(u.data(), u.data() + 4, out);
      return;
    }
    case Representation::axis_angle: {
      V axis;
      double angle;
      axis_angle_from_quat<double>(q, axis, angle);
      if (ref != nullptr) {
        const V ref_axis = unit_axis(ref + 1);
        if (angle == 0.0 && ref_axis.squaredNorm() > 0.0) {
          axis = ref_axis;  // identity: keep the axis where it was
        } else if (axis.dot(ref_axis) < 0.0) {
          axis = -axis;
          angle = -angle;
        }
        angle = nearest_turn(angle, ref[0]);
      }
      out[0] = angle;
      out[1] = axis[0];
      out[2] = axis[1];
      out[3] = axis[2];
      return;
    }
    case Representation::fixed:
    case Representation::euler: {
      V a = angles_from_quat<double>(q, o, kind_of(r));
      if (ref != nullptr) a = nearest_angles(a, Eigen::Map<const V>(ref), o, tie_ref);
      std::copy(a.data(), a.data() + 3, out);
      return;
    }
  }
}

void nearest_equivalent(const double* row, Representation r, AxisOrder o, const double* ref,
                        double* out) {
  const std::size_t width = channel_count(r), angles = r == Representation::axis_angle ? 1 : width;
  for (std::size_t c = 0; c < angles && r != Representation::quaternion; ++c) {
    if (!(std::abs(row[c]) <= kMaxBakeAngle && std::abs(ref[c]) <= kMaxBakeAngle)) {
      // Too few digits to move such angles by whole turns: the row as it is.
      std::copy(row, row + width, out);
      return;
    }
  }
  switch (r) {
    case Representation::quaternion: {
      const double sign = Eigen::Map<const Q>(row).dot(Eigen::Map<const Q>(ref)) < 0.0 ? -1.0 : 1.0;
      for (int c = 0; c < 4; ++c) out[c] = sign * row[c];
      return;
    }
    case Representation::axis_angle: {
      const V axis(row[1], row[2], row[3]);
      const double flip = axis.dot(unit_axis(ref + 1)) < 0.0 ? -1.0 : 1.0;
      out[0] = nearest_turn(flip * row[0], ref[0]);
      for (int c = 1; c < 4; ++c) out[c] = flip * row[c];
      return;
    }
    case Representation::fixed:
    case Representation::euler: {
      const V a = nearest_angles(Eigen::Map<const V>(row), Eigen::Map<const V>(ref), o, row);
      std::copy(a.data(), a.data() + 3, out);
      return;
    }
  }
}

}  // namespace detail

using namespace orientkit::detail;

/// Unit quaternion of the i-th value row of a representation.
Quat<double> quat_of_values(const double* v, Representation r, AxisOrder o, const char* argument,
                            std::size_t i) {
  switch (r) {
    case Representation::quaternion:
      return checked_unit_quat(argument, v, i);
    case Representation::axis_angle: {
      require_finite(argument, v, 4, i);
      const double* p = v + 4 * i;
      const V axis(p[1], p[2], p[3]);
      const double scale = axis.cwiseAbs().maxCoeff();
      if (scale == 0.0) return quat_identity<double>();
      return quat_from_axis_angle<double>(axis / scale, p[0]);
    }
    case Representation::fixed:
    case Representation::euler:
      require_finite(argument, v, 3, i);
      return quat_from_angles<double>(Eigen::Map<const V>(v + 3 * i), o, kind_of(r));
  }
  return quat_identity<double>();
}

std::size_t channel_count(Representation r) { return is_angles(r) ? 3 : 4; }

std::vector<double> convert_rotation(const double* values, std::size_t n, Representation from,
                                     AxisOrder from_order, Representation to, AxisOrder to_order) {
  const std::size_t width = channel_count(to);
  std::vector<double> out(n * width);
  for (std::size_t i = 0; i < n; ++i) {
    const Q q = quat_of_values(values, from, from_order, "values", i);
    write_values(q, to, to_order, i == 0 ? nullptr : &out[(i - 1) * width], &out[i * width]);
  }
  if (to == Representation::axis_angle) leading_identity_axes(out.data(), n);
  return out;
}

}  // namespace orientkit
