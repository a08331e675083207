// orientkit — continuous channel values of one orientation (internal header of values.cpp; see
// bake.hpp and values.hpp for the representations).
#pragma once

#include "orientkit/values.hpp"

namespace orientkit::detail {

AngleKind kind_of(Representation r);
bool is_angles(Representation r);

/// A unit axis from an axis-angle row's axis of any finite size (zero stays zero).
Vec3<double> unit_axis(const double* p);

/// The angle a + 2πm (m whole) nearest ref.
double nearest_turn(double a, double ref);

/// Of the angle triples equal to `a` (the other branch of the middle angle, and whole turns of
/// every angle), the one nearest `ref`; near ties (next to gimbal lock) go to the one nearest
/// `tie_ref` where it is given.
Vec3<double> nearest_angles(const Vec3<double>& a, const Vec3<double>& ref, AxisOrder o,
                            const double* tie_ref = nullptr);

/// Axis–angle rows [angle, x, y, z] that start a sequence at the identity have an arbitrary
/// axis; they take the axis of the first turned row, so that linear interpolation of the
/// channels does not blend two axes as the turn begins.
void leading_identity_axes(double* rows, std::size_t n);

/// Writes q in representation r. With a reference row (the previous sample's values) the result
/// is the equivalent row nearest it: quaternion sign toward it; axis–angle axis not flipped
/// against it and the angle unwrapped toward it; angles of either decomposition of the middle
/// angle and any whole turns of each angle, nearest it (ties next to gimbal lock go to
/// `tie_ref`). Without a reference, the canonical row.
void write_values(const Quat<double>& q, Representation r, AxisOrder o, const double* ref,
                  double* out, const double* tie_ref = nullptr);

/// The row equal to `row` (same orientation, found without a round trip through a quaternion)
/// nearest `ref`, by the rules of write_values: `row` itself, exactly, when it is the nearest.
/// Angles beyond kMaxBakeAngle (bake.hpp) are returned as they are.
void nearest_equivalent(const double* row, Representation r, AxisOrder o, const double* ref,
                        double* out);

}  // namespace orientkit::detail
